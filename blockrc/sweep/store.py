"""The results store: one SQLite file, one row per finished cell.

The store is written by the process that drives the sweep, one transaction per
finished group of runs, so a sweep killed at any moment (even with ``SIGKILL``)
leaves every result it had received on disk. The file is in WAL mode
(``PRAGMA journal_mode=WAL``, ``synchronous=NORMAL``): a commit survives the
death of the process; readers (``sqlite3 FILE``, another sweep's export) do not
block the writer.

Tables
------
``meta(name, value)``
    ``target``: the JSON description of what the sweep computes (model file or
    paper case, stop time, metrics); a resumed sweep must match it.
``results``
    ``key`` (cell key, primary key), ``params`` (canonical JSON of the cell),
    ``status`` (``"done"`` or ``"error"``), ``metrics`` (JSON), ``error`` (text),
    ``elapsed_s`` (run time on the worker [s]), ``worker`` (``host:pid``),
    ``computed_at`` (Unix time [s]), ``computations`` (how many times the cell was
    computed: 1 unless it was recomputed after an error).

One writer at a time
--------------------
A sweep writes its store inside :meth:`ResultStore.writing`, which holds an
exclusive lock (:class:`~.lock.StoreLock`) on ``FILE.lock``: a second sweep on
the same store is refused at once instead of redoing the first one's cells.
Readers need no lock.
"""

from __future__ import annotations

import contextlib
import json
import sqlite3
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Iterator, Optional, Union

from ..errors import BlockrcError
from .cells import canonical_json

_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (name TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS results (
    key TEXT PRIMARY KEY,
    params TEXT NOT NULL,
    status TEXT NOT NULL CHECK (status IN ('done', 'error')),
    metrics TEXT,
    error TEXT,
    elapsed_s REAL,
    worker TEXT,
    computed_at REAL NOT NULL,
    computations INTEGER NOT NULL DEFAULT 1
);
"""

_UPSERT = """
INSERT INTO results (key, params, status, metrics, error, elapsed_s, worker, computed_at)
VALUES (?, ?, ?, ?, ?, ?, ?, ?)
ON CONFLICT(key) DO UPDATE SET
    params = excluded.params, status = excluded.status, metrics = excluded.metrics,
    error = excluded.error, elapsed_s = excluded.elapsed_s, worker = excluded.worker,
    computed_at = excluded.computed_at, computations = results.computations + 1
"""


@dataclass(frozen=True)
class CellOutcome:
    """What one run of one cell produced.

    Attributes
    ----------
    key : str
        The cell key.
    params : dict
        The cell.
    metrics : dict or None
        ``name -> value`` (JSON-able) when the run succeeded.
    error : str or None
        The error message when it failed.
    elapsed_s : float
        Time spent on the worker [s] (the group's time divided among its cells
        when the cells ran as one batch).
    worker : str
        ``host:pid`` of the worker process.
    """

    key: str
    params: dict[str, Any]
    metrics: Optional[dict[str, Any]]
    error: Optional[str]
    elapsed_s: float
    worker: str

    @property
    def ok(self) -> bool:
        return self.error is None


@dataclass(frozen=True)
class StoredRow:
    """One row of the ``results`` table (see the module docstring)."""

    key: str
    params: dict[str, Any]
    status: str
    metrics: Optional[dict[str, Any]]
    error: Optional[str]
    elapsed_s: Optional[float]
    worker: Optional[str]
    computed_at: float
    computations: int


class StoreError(BlockrcError, ValueError):
    """The results store cannot be used (wrong file, another sweep's results, in use, ...)."""


class ResultStore:
    """A sweep's results in a SQLite file (see the module docstring).

    Parameters
    ----------
    path : str or Path
        The file; created with its folder if missing.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> with ResultStore(pathlib.Path(tempfile.mkdtemp()) / "s.sqlite") as store:
    ...     store.write([CellOutcome("k1", {"a": 1}, {"y": 2.0}, None, 0.1, "w")])
    ...     store.count(), store.get("k1").metrics
    (1, {'y': 2.0})
    """

    def __init__(self, path: Union[str, Path]) -> None:
        self.path = Path(path)
        if self.path.exists() and not self.path.is_file():
            raise StoreError("the results store must be a file", found=str(self.path))
        _check_writable(self.path)
        try:
            self._db = sqlite3.connect(str(self.path), timeout=30.0)
            mode = self._db.execute("PRAGMA journal_mode=WAL").fetchone()[0]
            self._db.execute("PRAGMA synchronous=NORMAL")
            self._db.executescript(_SCHEMA)
        except sqlite3.DatabaseError as exc:
            if _not_a_database(exc):
                raise StoreError("the file is not a blockrc results store (SQLite)", found=str(self.path),
                                 hint="give a new file name with --store") from exc
            raise StoreError("the results store cannot be written", found=str(self.path),
                             reason=f"SQLite: {exc}", hint="give a --store in a writable folder") from exc
        if str(mode).lower() != "wal":
            raise StoreError("the results store could not switch to WAL mode", found=f"journal_mode={mode}")

    # ------------------------------------------------------------ lifetime
    def close(self) -> None:
        """Close the connection (the data is already committed)."""
        self._db.close()

    def __enter__(self) -> "ResultStore":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    @contextlib.contextmanager
    def writing(self) -> Iterator["ResultStore"]:
        """Hold the store's writer lock (:class:`~.lock.StoreLock`) for the ``with`` block.

        Raises
        ------
        StoreError
            Another sweep holds the lock.
        """
        from .lock import StoreLock

        with StoreLock(self.path):
            yield self

    # ------------------------------------------------------------ target
    def get_target(self) -> Optional[dict[str, Any]]:
        """The description of the target this store holds results of, if any."""
        row = self._db.execute("SELECT value FROM meta WHERE name = 'target'").fetchone()
        return None if row is None else json.loads(row[0])

    def set_target(self, description: dict[str, Any]) -> None:
        """Record the target's description (replaces an earlier one)."""
        text = json.dumps(description, sort_keys=True)
        with self._db:
            self._db.execute("INSERT OR REPLACE INTO meta (name, value) VALUES ('target', ?)", (text,))

    # ------------------------------------------------------------ rows
    def write(self, outcomes: Iterable[CellOutcome]) -> None:
        """Store outcomes in one transaction (a cell computed again counts up ``computations``)."""
        now = time.time()
        rows = [
            (o.key, canonical_json(o.params), "done" if o.ok else "error",
             None if o.metrics is None else json.dumps(o.metrics, allow_nan=True),
             o.error, float(o.elapsed_s), o.worker, now)
            for o in outcomes
        ]
        with self._db:
            self._db.executemany(_UPSERT, rows)

    def done_keys(self) -> set[str]:
        """Keys of the cells that finished without error."""
        return {k for (k,) in self._db.execute("SELECT key FROM results WHERE status = 'done'")}

    def count(self, status: Optional[str] = None) -> int:
        """Number of rows (of one status, if given)."""
        if status is None:
            return int(self._db.execute("SELECT COUNT(*) FROM results").fetchone()[0])
        return int(self._db.execute("SELECT COUNT(*) FROM results WHERE status = ?", (status,)).fetchone()[0])

    def get(self, key: str) -> Optional[StoredRow]:
        """The row of one cell, or ``None``."""
        cur = self._db.execute(f"SELECT {_COLUMNS} FROM results WHERE key = ?", (key,))
        row = cur.fetchone()
        return None if row is None else _row(row)

    def rows(self, status: Optional[str] = "done") -> Iterator[StoredRow]:
        """All rows (of one status; ``None`` for all), in the order they were stored."""
        if status is None:
            cur = self._db.execute(f"SELECT {_COLUMNS} FROM results ORDER BY rowid")
        else:
            cur = self._db.execute(f"SELECT {_COLUMNS} FROM results WHERE status = ? ORDER BY rowid", (status,))
        for row in cur:
            yield _row(row)


_COLUMNS = "key, params, status, metrics, error, elapsed_s, worker, computed_at, computations"


def _row(row: tuple[Any, ...]) -> StoredRow:
    key, params, status, metrics, error, elapsed, worker, computed_at, computations = row
    return StoredRow(key, json.loads(params), status, None if metrics is None else json.loads(metrics),
                     error, elapsed, worker, float(computed_at), int(computations))


def _check_writable(path: Path) -> None:
    """Create the folder and open the file for appending, to report the system's reason if that fails."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(path, "ab"):
            pass
    except OSError as exc:
        raise StoreError("the results store cannot be written", found=str(path),
                         reason=exc.strerror or str(exc), hint="give a --store in a writable folder") from exc


def _not_a_database(exc: sqlite3.DatabaseError) -> bool:
    name = getattr(exc, "sqlite_errorname", None)
    if name is not None:
        return name == "SQLITE_NOTADB"
    return "not a database" in str(exc)
