"""Compiling CasADi functions to C with gcc, cached on disk by content hash.

The compiled path evaluates the fused diagram through CasADi's virtual machine by
default. With ``SimulationOptions(jit=True)`` its functions are instead generated
as C by CasADi's :class:`casadi.CodeGenerator`, compiled once with the system C
compiler into a shared library, and loaded back with :func:`casadi.external`.

The library's file name carries a SHA-256 of the generated source (plus the
compiler, its flags and the CasADi version), so the same diagram compiles once
per machine: later runs, other processes and Dask workers load the cached
library. Writes are atomic (compile to a temporary name, then rename), so
concurrent compilations of the same source are safe.

Cache folder: ``$BLOCKRC_CACHE_DIR``, else ``$XDG_CACHE_HOME/blockrc``, else
``~/.cache/blockrc``.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path
from typing import Sequence

import casadi as ca

from ..errors import SimulationError

#: Flags passed to the C compiler.
CFLAGS = ("-O2", "-fPIC", "-shared")


def cache_dir() -> Path:
    """The folder of compiled libraries (created on demand)."""
    env = os.environ.get("BLOCKRC_CACHE_DIR")
    if env:
        root = Path(env)
    else:
        root = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "blockrc"
    root.mkdir(parents=True, exist_ok=True)
    return root


def compiler() -> str:
    """The C compiler: ``$CC`` or gcc or cc; raises if none is installed."""
    for name in (os.environ.get("CC"), "gcc", "cc"):
        if name and shutil.which(name):
            return name
    raise SimulationError(
        "jit=True needs a C compiler, and none was found",
        expected="gcc or cc on PATH (or $CC)", found="none",
        hint="install gcc (Debian: apt-get install gcc) or simulate with jit=False",
    )


def compile_functions(
    functions: Sequence[ca.Function], stem: str, flags: Sequence[str] = CFLAGS, link: Sequence[Path] = ()
) -> list[ca.Function]:
    """Compile ``functions`` into one cached shared library and load them back.

    Parameters
    ----------
    functions : sequence of casadi.Function
        Functions with distinct names. A function whose derivative is needed by
        a caller (e.g. an ODE right-hand side in a Newton iteration) should be
        accompanied by its ``jacobian()``: :func:`casadi.external` finds it by its
        ``jac_<name>`` name in the same library.
    stem : str
        File name prefix of the library (for humans browsing the cache).
    flags : sequence of str
        Compiler flags (default ``-O2 -fPIC -shared``).
    link : sequence of Path
        Libraries (from :func:`compile_library`) whose functions the generated
        code calls, e.g. external functions compiled with other flags.

    Returns
    -------
    list of casadi.Function
        The loaded functions, in the order given.
    """
    library = compile_library(functions, stem, flags, link)
    return [ca.external(fn.name(), str(library)) for fn in functions]


def compile_library(
    functions: Sequence[ca.Function], stem: str, flags: Sequence[str] = CFLAGS, link: Sequence[Path] = ()
) -> Path:
    """The cached shared library of ``functions`` (compiled if missing); see :func:`compile_functions`."""
    cg = ca.CodeGenerator(f"{stem}.c", {"with_header": False})
    for fn in functions:
        cg.add(fn)
    source = cg.dump()
    cc = compiler()
    key = "\0".join([source, cc, *flags, *map(str, link), ca.__version__])
    digest = hashlib.sha256(key.encode()).hexdigest()[:20]
    library = cache_dir() / f"{stem}_{digest}.so"
    if not library.exists():
        _build(source, library, cc, flags, link)
    return library


def _build(source: str, library: Path, cc: str, flags: Sequence[str], link: Sequence[Path]) -> None:
    with tempfile.TemporaryDirectory(prefix="blockrc_cc_") as tmp:
        c_file = Path(tmp) / "functions.c"
        c_file.write_text(source)
        out = Path(tmp) / library.name
        libs: list[str] = []
        for lib in link:
            libs += [str(lib), f"-Wl,-rpath,{lib.parent}"]
        proc = subprocess.run(
            [cc, *flags, str(c_file), "-o", str(out), *libs, "-lm"], capture_output=True, text=True
        )
        if proc.returncode != 0:
            raise SimulationError(
                "the C compiler failed on the generated code", found=proc.stderr.strip()[-400:],
                hint="simulate with jit=False and report this diagram",
            )
        partial = library.with_name(f"{library.name}.{os.getpid()}.tmp")
        shutil.copyfile(out, partial)
        os.replace(partial, library)
