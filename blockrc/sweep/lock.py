"""One writer per results store: an exclusive advisory lock on ``STORE.lock``.

:class:`StoreLock` takes ``flock(LOCK_EX | LOCK_NB)`` on a file next to the
store (``fig9.sqlite.lock`` for ``fig9.sqlite``) and writes who holds it
(``host:pid`` and the start time) into it. A second sweep on the same store
fails at once with a :class:`~.store.StoreError` that names the holder. The
operating system drops the lock when the holding process ends, however it ends
(even with ``SIGKILL``), so no stale lock survives a crash. The lock file itself
stays (removing it would let two processes lock two different files).
"""

from __future__ import annotations

import datetime
import json
import os
import socket
import sys
from pathlib import Path
from typing import Any, Optional, Union

from .store import StoreError

if sys.platform == "win32":  # pragma: no cover - the sweep is tested on Linux
    import msvcrt

    def _try_lock(fd: int) -> bool:
        try:
            msvcrt.locking(fd, msvcrt.LK_NBLCK, 1)
        except OSError:
            return False
        return True
else:
    import fcntl

    def _try_lock(fd: int) -> bool:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            return False
        return True


def lock_path(store: Union[str, Path]) -> Path:
    """The lock file of a store: ``STORE.lock`` next to it."""
    store = Path(store)
    return store.with_name(store.name + ".lock")


class StoreLock:
    """The writer lock of one results store (a context manager).

    Parameters
    ----------
    store : str or Path
        The store file.

    Raises
    ------
    StoreError
        On entry, if another process (or another ``StoreLock`` in this process)
        holds the lock, or the lock file cannot be created.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> store = pathlib.Path(tempfile.mkdtemp()) / "s.sqlite"
    >>> with StoreLock(store):
    ...     try:
    ...         StoreLock(store).__enter__()
    ...     except StoreError as exc:
    ...         print(exc.message)
    the results store is in use by another sweep
    """

    def __init__(self, store: Union[str, Path]) -> None:
        self.store = Path(store)
        self.path = lock_path(self.store)
        self._fd: Optional[int] = None

    def __enter__(self) -> "StoreLock":
        try:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            raise StoreError("the results store cannot be locked", found=str(self.path),
                             reason=exc.strerror or str(exc)) from exc
        if not _try_lock(fd):
            holder = _read_holder(fd)
            os.close(fd)
            raise StoreError(
                "the results store is in use by another sweep", found=str(self.store),
                holder=holder or "another process", lock=str(self.path),
                hint="wait for that sweep to finish (then --resume skips its cells), or give another --store",
            )
        os.ftruncate(fd, 0)
        started = datetime.datetime.now().astimezone().isoformat(timespec="seconds")
        os.write(fd, json.dumps({"host": socket.gethostname(), "pid": os.getpid(), "started": started}).encode())
        self._fd = fd
        return self

    def __exit__(self, *exc: Any) -> None:
        if self._fd is not None:
            os.close(self._fd)  # closing the descriptor releases the lock
            self._fd = None


def _read_holder(fd: int) -> Optional[str]:
    try:
        os.lseek(fd, 0, os.SEEK_SET)
        info = json.loads(os.read(fd, 4096).decode() or "{}")
        return f"{info['host']}:{info['pid']}, since {info['started']}"
    except (OSError, ValueError, KeyError, TypeError):
        return None
