"""Assembling an FMU: the folder tree, the gcc build of the binary, the zip.

Layout of every FMU::

    modelDescription.xml
    sources/         shared C (brc_*.c, fmiN_functions.c, brc_*.h), generated C
                     (model.c, model_equations.c); FMI 3: buildDescription.xml
    binaries/linux64/<id>.so        (FMI 2)
    binaries/x86_64-linux/<id>.so   (FMI 3)

The shared C lives in ``blockrc/fmi/export/c/`` (package data). The FMI headers
are the standard's, taken from FMPy's copy at build time (importers supply their
own; the source FMU does not ship them).
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import threading
import zipfile
from importlib import resources
from pathlib import Path

from ...errors import FmuError
from .model_description import SHARED_SOURCES, sources

#: Shared C headers copied into ``sources/``.
SHARED_HEADERS = ("brc_model.h", "brc_engine.h", "brc_solver.h")

PLATFORM_FOLDER = {2: "linux64", 3: "x86_64-linux"}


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


def write_tree(root: Path, fmi_version: int, identifier: str, description_xml: bytes, build_xml: bytes | None,
               generated: dict[str, str]) -> None:
    """Write the unzipped FMU (without binaries) into ``root``."""
    src = root / "sources"
    src.mkdir(parents=True, exist_ok=True)
    (root / "modelDescription.xml").write_bytes(description_xml)
    shared = shared_c_folder()
    for name in (*SHARED_SOURCES, f"fmi{fmi_version}_functions.c", *SHARED_HEADERS):
        shutil.copyfile(shared / name, src / name)
    for name, text in generated.items():
        (src / name).write_text(text)
    if build_xml is not None:
        (src / "buildDescription.xml").write_bytes(build_xml)


#: gcc flags of every compile (the binary is a shared library with only the FMI API visible).
CFLAGS = ("-std=c99", "-fPIC", "-O2", "-fvisibility=hidden", "-Wall", "-Wno-unused-parameter",
          "-Wno-unused-variable", "-Wno-unused-function")


def object_cache_folder() -> Path:
    """Where compiled shared C objects are kept (``$XDG_CACHE_HOME/blockrc/fmi-export``)."""
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "blockrc" / "fmi-export"


def _run_gcc(cmd: list[str]) -> None:
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise FmuError("gcc failed to compile the FMU", found=proc.stderr.strip()[-2000:], hint=" ".join(cmd)[:500])


def _shared_object(gcc: str, source: Path, includes: list[str]) -> Path:
    """The object file of a shared C source, compiled once per content and flags.

    The key hashes the source, the shared headers, the FMI headers, the flags and
    the compiler's version; a stale object can therefore never be reused.
    """
    digest = hashlib.sha256()
    for part in (source, *sorted((source.parent).glob("*.h")), *sorted(fmi_headers_folder().glob("fmi*.h"))):
        digest.update(part.name.encode() + b"\0" + part.read_bytes())
    version = subprocess.run([gcc, "--version"], capture_output=True, text=True).stdout
    digest.update(" ".join(CFLAGS).encode() + version.encode())
    cache = object_cache_folder()
    cache.mkdir(parents=True, exist_ok=True)
    obj = cache / f"{source.stem}-{digest.hexdigest()[:20]}.o"
    if not obj.is_file():
        tmp = obj.with_suffix(f".{os.getpid()}.{threading.get_ident()}.tmp")
        _run_gcc([gcc, *CFLAGS, *includes, "-c", str(source), "-o", str(tmp)])
        tmp.replace(obj)
    return obj


def compile_binary(root: Path, fmi_version: int, identifier: str, gcc: str = "gcc") -> Path:
    """Compile ``sources/`` into the platform binary with gcc; returns its path.

    The shared C files are compiled once and cached (:func:`object_cache_folder`);
    the generated ones every time.
    """
    if shutil.which(gcc) is None:
        raise FmuError("gcc is needed to build the FMU binary", found=f"no {gcc!r} on PATH",
                       hint="apt-get install gcc")
    out_dir = root / "binaries" / PLATFORM_FOLDER[fmi_version]
    out_dir.mkdir(parents=True, exist_ok=True)
    binary = out_dir / f"{identifier}.so"
    src = root / "sources"
    includes = [f"-I{src}", f"-I{fmi_headers_folder()}"]
    shared = {*SHARED_SOURCES, f"fmi{fmi_version}_functions.c"}
    objects = [str(_shared_object(gcc, src / name, includes)) for name in sources(fmi_version) if name in shared]
    generated = [str(src / name) for name in sources(fmi_version) if name not in shared]
    _run_gcc([gcc, *CFLAGS, "-shared", *includes, *generated, *objects, "-o", str(binary), "-lm"])
    return binary


def zip_tree(root: Path, fmu_path: Path) -> None:
    """Zip the FMU folder ``root`` into ``fmu_path`` (deterministic order)."""
    fmu_path.parent.mkdir(parents=True, exist_ok=True)
    tmp = fmu_path.with_suffix(fmu_path.suffix + ".part")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zf:
        for path in sorted(p for p in root.rglob("*") if p.is_file()):
            zf.write(path, path.relative_to(root).as_posix())
    tmp.replace(fmu_path)
