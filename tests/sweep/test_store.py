"""The SQLite results store: round trip, WAL mode, upsert counter, bad files."""

import sqlite3

import pytest

from blockrc.sweep import CellOutcome, ResultStore, StoreError, cell_key


def outcome(params, metrics=None, error=None):
    return CellOutcome(cell_key(params), params, metrics, error, 0.25, "host:1")


def test_round_trip_through_a_reopened_file(tmp_path):
    path = tmp_path / "sub" / "s.sqlite"
    cells = [{"gamma": g, "seed": s} for g in (0.0, 0.5) for s in (0, 1)]
    with ResultStore(path) as store:
        store.set_target({"kind": "test", "n": 1})
        store.write([outcome(c, {"max_error": 0.1 * i, "per_cycle": [i, i + 1]}) for i, c in enumerate(cells)])
        store.write([outcome({"gamma": 9.0, "seed": 0}, error="SolverError: boom")])
    with ResultStore(path) as store:
        assert store.get_target() == {"kind": "test", "n": 1}
        assert store.count() == 5 and store.count("done") == 4 and store.count("error") == 1
        rows = list(store.rows())
        assert [r.params for r in rows] == cells
        assert [r.metrics for r in rows] == [{"max_error": 0.1 * i, "per_cycle": [i, i + 1]} for i in range(4)]
        assert store.done_keys() == {cell_key(c) for c in cells}
        failed = store.get(cell_key({"gamma": 9.0, "seed": 0}))
        assert failed.status == "error" and failed.error == "SolverError: boom" and failed.metrics is None
        assert store.get("nope") is None


def test_file_is_in_wal_mode(tmp_path):
    path = tmp_path / "s.sqlite"
    with ResultStore(path) as store:
        store.write([outcome({"k": 1}, {"y": 1.0})])
        other = sqlite3.connect(path)  # a reader while the writer is open
        assert other.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
        assert other.execute("SELECT COUNT(*) FROM results").fetchone()[0] == 1
        other.close()


def test_writing_a_cell_again_counts_the_computation(tmp_path):
    with ResultStore(tmp_path / "s.sqlite") as store:
        store.write([outcome({"k": 1}, error="boom")])
        store.write([outcome({"k": 1}, {"y": 2.0})])
        row = store.get(cell_key({"k": 1}))
        assert (row.status, row.metrics, row.error, row.computations) == ("done", {"y": 2.0}, None, 2)


def test_a_file_that_is_not_sqlite_is_an_error(tmp_path):
    path = tmp_path / "notes.sqlite"
    path.write_text("not a database, just text that is long enough to be read as a header\n" * 20)
    with pytest.raises(StoreError, match="not a blockrc results store") as info:
        ResultStore(path)
    assert info.value.context["found"] == str(path)
