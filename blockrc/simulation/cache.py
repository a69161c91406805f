"""The on-disk cache of compiled and traced artefacts, shared by every process.

blockrc keeps what is expensive to make -- shared libraries compiled from
generated C, whole-run functions traced from a diagram (and their metadata) --
in one folder, each entry named by a content hash, so that a later process, a
Dask worker or another sweep finds it instead of making it again.

Location: ``$BLOCKRC_CACHE_DIR`` if set, else the platform's user cache folder
(:func:`platformdirs.user_cache_dir`: ``$XDG_CACHE_HOME/blockrc`` or
``~/.cache/blockrc`` on Linux, ``~/Library/Caches/blockrc`` on macOS,
``%LOCALAPPDATA%\\blockrc\\Cache`` on Windows).

Entries are files ``blockrc_<stem>_<digest>.<ext>``; the files of one digest
form one entry (a library and its metadata) and are evicted together. Writes are
atomic (a temporary name, then :func:`os.replace`), so processes that make the
same entry at once are safe; :func:`lock` lets them take turns, so that an
entry is made once per machine. Every use marks the entry's files as used
(access time); when the folder grows past the size cap
(``$BLOCKRC_CACHE_MAX_MB``, default :data:`DEFAULT_MAX_BYTES`), the least
recently used entries are removed first.

The module counts what this process made and found (:func:`counters`): a
``trace`` is a whole-run function built from a diagram, a ``compile`` a call of
the C compiler, a ``hit`` an artefact loaded from the folder.
"""

from __future__ import annotations

import contextlib
import os
import re
import time
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator, Optional, Union

from ..errors import ParameterError

#: Environment variable naming the cache folder.
DIR_VARIABLE = "BLOCKRC_CACHE_DIR"
#: Environment variable with the size cap [MB].
MAX_MB_VARIABLE = "BLOCKRC_CACHE_MAX_MB"
#: Size cap when ``$BLOCKRC_CACHE_MAX_MB`` is not set [bytes].
DEFAULT_MAX_BYTES = 1024 * 1024 * 1024
#: Every entry file starts with this; nothing else in the folder is touched.
PREFIX = "blockrc_"

_ENTRY = re.compile(r"^(blockrc_.*_[0-9a-f]{16,64})\.[A-Za-z0-9.]+$")
_COUNTS: Counter[str] = Counter()


def cache_dir() -> Path:
    """The cache folder (created on demand)."""
    env = os.environ.get(DIR_VARIABLE)
    if env:
        root = Path(env).expanduser()
    else:
        from platformdirs import user_cache_dir

        root = Path(user_cache_dir("blockrc", appauthor=False))
    root.mkdir(parents=True, exist_ok=True)
    return root


def max_bytes() -> int:
    """The size cap [bytes]: ``$BLOCKRC_CACHE_MAX_MB`` or :data:`DEFAULT_MAX_BYTES`."""
    text = os.environ.get(MAX_MB_VARIABLE)
    if not text:
        return DEFAULT_MAX_BYTES
    try:
        value = float(text)
    except ValueError:
        value = -1.0
    if not value > 0:
        raise ParameterError(
            "the cache size cap must be a positive number of megabytes", parameter=MAX_MB_VARIABLE,
            found=repr(text), hint=f"e.g. {MAX_MB_VARIABLE}=500",
        )
    return int(value * 1024 * 1024)


def entry_path(name: str) -> Path:
    """Where the cache file ``name`` (``blockrc_<stem>_<digest>.<ext>``) lives."""
    if not _ENTRY.match(name):
        raise ParameterError("not a cache file name", expected="blockrc_<stem>_<hex digest>.<ext>", found=name)
    return cache_dir() / name


def lookup(name: str) -> Optional[Path]:
    """The cache file ``name`` if it exists (marked as used), else None."""
    path = entry_path(name)
    try:
        made_ns = path.stat().st_mtime_ns
        os.utime(path, ns=(time.time_ns(), made_ns))  # last use: the access time (the file's age stays)
    except FileNotFoundError:
        return None
    return path


def store(name: str, data: Union[bytes, Path]) -> Path:
    """Write ``data`` (bytes, or a file to copy) as the cache file ``name``, atomically.

    Then removes least recently used entries while the folder exceeds the size cap
    (never the entry just written).
    """
    path = entry_path(name)
    partial = path.with_name(f"{name}.{os.getpid()}.{time.monotonic_ns()}.tmp")
    content = data.read_bytes() if isinstance(data, Path) else data
    partial.write_bytes(content)
    os.replace(partial, path)
    evict(keep=_group(name))
    return path


@contextlib.contextmanager
def lock(name: str) -> Iterator[None]:
    """Hold the machine-wide lock ``name`` (a file under ``locks/`` in the cache folder).

    Processes that would make the same entry take it in turn: the first makes
    it, the others then find it. Where file locks are not available the block
    runs unlocked (entries are still written atomically).
    """
    folder = cache_dir() / "locks"
    folder.mkdir(exist_ok=True)
    try:
        import fcntl
    except ImportError:  # pragma: no cover - Windows
        yield
        return
    with open(folder / f"{name}.lock", "a") as fh:
        fcntl.flock(fh.fileno(), fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh.fileno(), fcntl.LOCK_UN)


def count(event: str, n: int = 1) -> None:
    """Count an event of this process (``"trace"``, ``"compile"``, ``"hit"``, ...)."""
    _COUNTS[event] += n


def counters() -> dict[str, int]:
    """What this process traced, compiled and loaded so far, by event."""
    return {key: _COUNTS.get(key, 0) for key in ("trace", "compile", "hit", *sorted(set(_COUNTS) - {"trace", "compile", "hit"}))}


@dataclass(frozen=True)
class CacheEntry:
    """One entry: the files of one digest."""

    name: str
    files: tuple[Path, ...]
    size_bytes: int
    last_used: float


@dataclass(frozen=True)
class CacheInfo:
    """The cache folder, its entries and its cap."""

    path: Path
    entries: tuple[CacheEntry, ...]
    max_bytes: int

    @property
    def size_bytes(self) -> int:
        return sum(e.size_bytes for e in self.entries)

    def format(self) -> str:
        """The text ``blockrc cache info`` prints."""
        kinds = Counter(_kind(e.name) for e in self.entries)
        lines = [
            f"{'folder':<10}{self.path}",
            f"{'entries':<10}{len(self.entries)}" + (f" ({', '.join(f'{n} {k}' for k, n in sorted(kinds.items()))})"
                                                     if kinds else ""),
            f"{'size':<10}{_megabytes(self.size_bytes)} of {_megabytes(self.max_bytes)} "
            f"(cap: ${MAX_MB_VARIABLE}, location: ${DIR_VARIABLE})",
        ]
        return "\n".join(lines)


def entries() -> list[CacheEntry]:
    """The entries of the cache folder, least recently used first."""
    groups: dict[str, list[Path]] = {}
    for path in cache_dir().iterdir():
        match = _ENTRY.match(path.name)
        if match and not path.name.endswith(".tmp") and path.is_file():
            groups.setdefault(match.group(1), []).append(path)
    out = []
    for name, files in groups.items():
        stats = []
        for f in files:
            try:
                stats.append(f.stat())
            except FileNotFoundError:  # removed by another process meanwhile
                continue
        if stats:
            out.append(CacheEntry(name, tuple(sorted(files)), sum(s.st_size for s in stats),
                                  max(max(s.st_atime, s.st_mtime) for s in stats)))
    return sorted(out, key=lambda e: e.last_used)


def info() -> CacheInfo:
    """The cache folder, its entries and its size cap."""
    return CacheInfo(cache_dir(), tuple(entries()), max_bytes())


def evict(limit_bytes: Optional[int] = None, keep: Optional[str] = None) -> list[CacheEntry]:
    """Remove least recently used entries until the folder is at most ``limit_bytes``.

    Parameters
    ----------
    limit_bytes : int, optional
        Default :func:`max_bytes`.
    keep : str, optional
        An entry never removed (the one just written).

    Returns
    -------
    list of CacheEntry
        The entries removed.
    """
    limit = max_bytes() if limit_bytes is None else int(limit_bytes)
    present = entries()
    total = sum(e.size_bytes for e in present)
    removed = []
    for entry in present:
        if total <= limit:
            break
        if entry.name == keep:
            continue
        _remove(entry)
        total -= entry.size_bytes
        removed.append(entry)
    return removed


def clear() -> int:
    """Remove every entry (and stale temporary files); the number of files removed."""
    n = 0
    for path in cache_dir().iterdir():
        if path.name.startswith(PREFIX) and path.is_file():
            try:
                path.unlink()
                n += 1
            except FileNotFoundError:
                pass
    return n


def _remove(entry: CacheEntry) -> None:
    for f in entry.files:
        try:
            f.unlink()  # a library loaded by a running process stays mapped there
        except FileNotFoundError:
            pass


def _group(name: str) -> str:
    match = _ENTRY.match(name)
    return match.group(1) if match else name


def _kind(entry_name: str) -> str:
    body = entry_name[len(PREFIX):]
    return "whole-run functions" if body.startswith("run_") else "libraries"


def _megabytes(n: int) -> str:
    return f"{n / (1024 * 1024):.1f} MB"
