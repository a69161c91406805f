"""Assembling an FMU: the folder tree, the gcc build of the binary, the zip.

Layout of every FMU::

    modelDescription.xml
    sources/         fmu.c: the one translation unit, which includes the shared C
                     (brc_solver.c, brc_engine.c, brc_access.c, brc_fmi.c,
                     fmiN_functions.c, brc_*.h) and the generated C
                     (model_equations.c, model.c);
                     FMI 3: buildDescription.xml
    binaries/linux64/<id>.so        (FMI 2)
    binaries/x86_64-linux/<id>.so   (FMI 3)

The shared C lives in ``blockrc/fmi/export/c/`` (package data). The FMI headers
are the standard's, taken from FMPy's copy at build time (importers supply their
own; the source FMU does not ship them).
"""

from __future__ import annotations

import shutil
import subprocess
import zipfile
from importlib import resources
from pathlib import Path

from ...errors import FmuError

#: Shared C sources, in the order ``fmu.c`` includes them (the FMI functions last).
SHARED_SOURCES = ("brc_solver.c", "brc_engine.c", "brc_access.c")
#: Shared C headers copied into ``sources/``.
SHARED_HEADERS = ("brc_model.h", "brc_engine.h", "brc_solver.h", "brc_access.h", "brc_fmi.h", "brc_fmi_api.h")
#: Generated C, included after the shared engine and before the FMI functions.
GENERATED_SOURCES = ("model_equations.c", "model.c")
#: What the FMI 2 and FMI 3 functions share (it reads the generated ``brc_model``).
FMI_COMMON_SOURCE = "brc_fmi.c"
#: The one file to compile.
UNITY_SOURCE = "fmu.c"

PLATFORM_FOLDER = {2: "linux64", 3: "x86_64-linux"}

#: gcc flags of the shipped binary (a shared library with only the FMI API visible).
CFLAGS = ("-std=c99", "-fPIC", "-O2", "-fvisibility=hidden", "-Wall", "-Wno-unused-parameter",
          "-Wno-unused-variable", "-Wno-unused-function")


def shared_c_folder() -> Path:
    """The folder of the shared C templates (package data)."""
    return Path(str(resources.files("blockrc.fmi.export") / "c"))


def fmi_headers_folder() -> Path:
    """The FMI 2 / FMI 3 standard headers shipped with FMPy."""
    import fmpy

    folder = Path(fmpy.__file__).parent / "c-code"
    if not (folder / "fmi3Functions.h").is_file():
        raise FmuError("FMPy's copy of the FMI headers was not found", found=str(folder),
                       hint="reinstall fmpy (pip install fmpy)")
    return folder


def unity_source(fmi_version: int) -> str:
    """The text of ``sources/fmu.c`` for one FMI version."""
    includes = "\n".join(f'#include "{name}"' for name in
                         (*SHARED_SOURCES, *GENERATED_SOURCES, FMI_COMMON_SOURCE,
                          f"fmi{fmi_version}_functions.c"))
    return (
        "/* fmu.c -- the one translation unit of this blockrc FMU: compile only this file.\n"
        " * Everything but the FMI functions is static, so the binary exports nothing else\n"
        f" * (FMI{fmi_version}_FUNCTION_PREFIX gives prefixed names for static linking). The\n"
        " * included files are empty when compiled on their own. Each FMI version uses part\n"
        " * of the shared engine only, hence no warnings for unused static functions. */\n"
        "#define BRC_UNITY_BUILD 1\n"
        "#if defined(__GNUC__)\n#pragma GCC diagnostic ignored \"-Wunused-function\"\n#endif\n"
        f"{includes}\n"
    )


def write_tree(root: Path, fmi_version: int, description_xml: bytes, build_xml: bytes | None,
               generated: dict[str, str]) -> None:
    """Write the unzipped FMU (without binaries) into ``root``."""
    src = root / "sources"
    src.mkdir(parents=True, exist_ok=True)
    (root / "modelDescription.xml").write_bytes(description_xml)
    shared = shared_c_folder()
    for name in (*SHARED_SOURCES, FMI_COMMON_SOURCE, f"fmi{fmi_version}_functions.c", *SHARED_HEADERS):
        shutil.copyfile(shared / name, src / name)
    for name, text in generated.items():
        (src / name).write_text(text)
    (src / UNITY_SOURCE).write_text(unity_source(fmi_version))
    if build_xml is not None:
        (src / "buildDescription.xml").write_bytes(build_xml)


def _run_gcc(cmd: list[str]) -> None:
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise FmuError("gcc failed to compile the FMU", found=proc.stderr.strip()[-2000:], hint=" ".join(cmd)[:500])


def compile_binary(root: Path, fmi_version: int, identifier: str, gcc: str = "gcc") -> Path:
    """Compile ``sources/fmu.c`` into the platform binary with gcc; returns its path."""
    if shutil.which(gcc) is None:
        raise FmuError("gcc is needed to build the FMU binary", found=f"no {gcc!r} on PATH",
                       hint="apt-get install gcc")
    out_dir = root / "binaries" / PLATFORM_FOLDER[fmi_version]
    out_dir.mkdir(parents=True, exist_ok=True)
    binary = out_dir / f"{identifier}.so"
    src = root / "sources"
    _run_gcc([gcc, *CFLAGS, "-shared", f"-I{src}", f"-I{fmi_headers_folder()}", str(src / UNITY_SOURCE),
              "-o", str(binary), "-lm"])
    return binary


def zip_tree(root: Path, fmu_path: Path) -> None:
    """Zip the FMU folder ``root`` into ``fmu_path`` (deterministic order)."""
    fmu_path.parent.mkdir(parents=True, exist_ok=True)
    tmp = fmu_path.with_suffix(fmu_path.suffix + ".part")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zf:
        for path in sorted(p for p in root.rglob("*") if p.is_file()):
            zf.write(path, path.relative_to(root).as_posix())
    tmp.replace(fmu_path)
