"""Compiling CasADi functions to C with gcc, cached on disk by content hash.

The compiled path evaluates the fused diagram through CasADi's virtual machine by
default. With ``SimulationOptions(jit=True)`` its functions are instead generated
as C by CasADi's :class:`casadi.CodeGenerator`, compiled once with the system C
compiler into a shared library, and loaded back with :func:`casadi.external`.

:func:`compile_library` names the library by a SHA-256 of the generated source
(plus the compiler, its flags and the CasADi version), so the same functions
compile once per machine: later runs, other processes and Dask workers load the
cached library. :func:`compile_source` compiles source under a name the caller
chose (the whole-run functions of :mod:`~blockrc.simulation.unrolled` are named
by the hash of what they were traced from, so they are found without generating
any C). Libraries live in the cache folder of :mod:`~blockrc.simulation.cache`
(``$BLOCKRC_CACHE_DIR`` or the platform's user cache folder), are written
atomically and evicted least recently used first.
"""

from __future__ import annotations

import hashlib
import os
import platform
import sys
import shutil
import subprocess
import tempfile
from functools import lru_cache
from pathlib import Path
from typing import Sequence

import casadi as ca

from ..errors import SimulationError
from ..framework.names import identifier
from . import cache
from .cache import cache_dir

#: Flags passed to the C compiler.
CFLAGS = ("-O2", "-fPIC", "-shared")

__all__ = ["CFLAGS", "cache_dir", "compiler", "compile_functions", "compile_library", "compile_source",
           "generate_source", "machine_tag", "optimising_flags"]


#: What newer compilers (gcc 14) reject by default is rejected everywhere, so that code
#: that compiles here compiles on every compiler.
STRICT_FLAGS = ("-Werror=int-conversion", "-Werror=incompatible-pointer-types",
                "-Werror=implicit-function-declaration")


def optimising_flags() -> tuple[str, ...]:
    """Flags for hot generated code: ``-O3``, and ``-march=native`` with gcc on x86-64 Linux.

    Code built for this processor may not run on another one; callers that
    cache it put :func:`machine_tag` into the cache key.
    """
    flags = ["-O3", "-fno-semantic-interposition", *STRICT_FLAGS, "-fPIC", "-shared"]
    if sys.platform.startswith("linux") and platform.machine() in ("x86_64", "AMD64") and "gcc" in compiler():
        flags.insert(1, "-march=native")
    return tuple(flags)


@lru_cache(maxsize=None)
def machine_tag() -> str:
    """The processor: machine, model and instruction-set flags, hashed (16 hex digits)."""
    text = platform.machine() + platform.processor()
    try:
        with open("/proc/cpuinfo") as fh:
            info = fh.read()
        text += "".join(line for line in info.splitlines(keepends=True)[:40]
                        if line.startswith(("model name", "flags", "vendor_id", "Features", "CPU part")))
    except OSError:
        pass
    return hashlib.sha256(text.encode()).hexdigest()[:16]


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


def generate_source(functions: Sequence[ca.Function], stem: str) -> str:
    """The C source of ``functions`` (and everything they call), one file."""
    cg = ca.CodeGenerator(f"{stem}.c", {"with_header": False})
    for fn in functions:
        cg.add(fn)
    return cg.dump()


def compile_library(
    functions: Sequence[ca.Function], stem: str, flags: Sequence[str] = CFLAGS, link: Sequence[Path] = ()
) -> Path:
    """The cached shared library of ``functions`` (compiled if missing); see :func:`compile_functions`."""
    source = generate_source(functions, stem)
    cc = compiler()
    key = "\0".join([source, cc, *flags, *map(str, link), ca.__version__])
    digest = hashlib.sha256(key.encode()).hexdigest()[:20]
    name = f"{_stem(stem)}_{digest}.so"
    library = cache.lookup(name)
    if library is not None:
        cache.count("hit")
        return library
    return compile_source(source, name, flags, link)


def compile_source(source: str, name: str, flags: Sequence[str] = CFLAGS, link: Sequence[Path] = ()) -> Path:
    """Compile C ``source`` into the cache file ``name`` (``blockrc_<stem>_<digest>.so``).

    The caller makes ``name`` unique for what the source computes (a content
    hash); the compiler's flags should be part of that hash.
    """
    cc = compiler()
    path = cache.entry_path(name)
    with tempfile.TemporaryDirectory(prefix="blockrc_cc_") as tmp:
        c_file = Path(tmp) / "functions.c"
        c_file.write_text(source)
        out = Path(tmp) / path.name
        libs: list[str] = []
        for lib in link:
            libs += [str(lib), f"-Wl,-rpath,{lib.parent}"]
        cache.count("compile")
        proc = subprocess.run(
            [cc, *flags, str(c_file), "-o", str(out), *libs, "-lm"], capture_output=True, text=True
        )
        if proc.returncode != 0:
            raise SimulationError(
                "the C compiler failed on the generated code", found=proc.stderr.strip()[-400:],
                hint="simulate with jit=False and report this diagram",
            )
        return cache.store(name, out)


def _stem(stem: str) -> str:
    return identifier(stem if stem.startswith(cache.PREFIX) else cache.PREFIX + stem)
