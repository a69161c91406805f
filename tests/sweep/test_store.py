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


# ------------------------------------------------------------ one writer at a time
def test_a_second_writer_of_one_store_is_refused(tmp_path, cheap_model):
    import os
    import socket

    from blockrc.sweep import ModelFileTarget, ParameterGrid, run_sweep
    from blockrc.sweep.lock import StoreLock, lock_path

    path = tmp_path / "s.sqlite"
    grid = ParameterGrid({"gain.K": [1.0, 2.0]})
    with ResultStore(path) as store, store.writing():
        with pytest.raises(StoreError, match="in use by another sweep") as info:
            run_sweep(ModelFileTarget(cheap_model), grid, path, workers=0, progress=False, resume=True)
        assert info.value.context["holder"].startswith(f"{socket.gethostname()}:{os.getpid()}, since ")
        assert info.value.context["lock"] == str(lock_path(path))
        with pytest.raises(StoreError, match="in use by another sweep"):
            StoreLock(path).__enter__()
    assert not ResultStore(path).count()  # the refused sweep computed nothing
    summary = run_sweep(ModelFileTarget(cheap_model), grid, path, workers=0, progress=False, resume=True)
    assert summary.computed == 2  # the lock went away with its holder


@pytest.mark.timeout(120)
def test_two_resumed_sweeps_of_one_store_do_not_redo_cells(tmp_path):
    """Two `blockrc sweep --resume` processes: the second refuses at once; every cell is computed once."""
    import subprocess
    import sys
    import time
    from pathlib import Path

    model = Path(__file__).resolve().parent / "models" / "faulty_lag.py"
    path = tmp_path / "s.sqlite"
    command = [sys.executable, "-m", "blockrc.cli", "sweep", str(model), "--param", "variant=" + ",".join(map(str, range(8))),
               "--sleep-s", "0.4", "--workers", "0", "--store", str(path), "--resume", "--no-progress"]
    first = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and _count(path) < 1 and first.poll() is None:
            time.sleep(0.05)
        assert first.poll() is None and _count(path) >= 1, "the first sweep did not start in time"
        second = subprocess.run(command, capture_output=True, text=True, timeout=60)
        assert second.returncode == 2, second.stderr
        assert second.stderr.startswith("error: the results store is in use by another sweep")
        assert f":{first.pid}, since " in second.stderr and "Traceback" not in second.stderr
        out, err = first.communicate(timeout=60)
    finally:
        first.kill()
    assert first.returncode == 0, err
    third = subprocess.run(command, capture_output=True, text=True, timeout=60)
    assert third.returncode == 0 and "0 computed now, 8 skipped" in third.stdout, third.stderr
    with ResultStore(path) as store:
        assert [r.computations for r in store.rows()] == [1] * 8


def _count(path):
    try:
        db = sqlite3.connect(path, timeout=5)
        try:
            return db.execute("SELECT COUNT(*) FROM results").fetchone()[0]
        finally:
            db.close()
    except sqlite3.Error:
        return 0


# ------------------------------------------------------------ a store that cannot be written
@pytest.mark.parametrize("where", ["under a regular file", "read-only place"])
def test_an_unwritable_store_is_reported_as_such(tmp_path, where):
    if where == "under a regular file":
        (tmp_path / "plain").write_text("a file, not a folder\n")
        path = tmp_path / "plain" / "s.sqlite"
    else:
        path = _read_only_place() / "s.sqlite"
    with pytest.raises(StoreError, match="the results store cannot be written") as info:
        ResultStore(path)
    err = info.value
    assert err.context["found"] == str(path) and err.context["reason"]
    assert "not a blockrc results store" not in str(err)


def _read_only_place():
    """A folder nobody may create files in, root included (sysfs)."""
    from pathlib import Path

    return Path("/sys")
