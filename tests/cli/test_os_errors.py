"""The command line and the operating system: one line, no traceback, the right exit code.

OS errors (a file under a regular file, a read-only place), a model that calls
``sys.exit()``, and Ctrl-C (a real ``SIGINT`` to a real ``blockrc simulate``).
"""

import csv
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from blockrc.cli.main import main
from blockrc.cli.simulate import PARTIAL_CSV, interrupted
from blockrc.simulation import simulate
from blockrc.sweep import ResultStore

GOOD = """
from blockrc import Constant, DiagramBuilder, Integrator

STOP_TIME = 1.0

def build():
    b = DiagramBuilder("good")
    c = b.add(Constant("c", 1.0))
    x = b.add(Integrator("x"))
    b.connect(c.output("y"), x.input("u"))
    b.export_output(x.output("y"), "y")
    return b.build()
"""
#: A folder nobody may create files in, root included, and what the system says about it.
READ_ONLY = Path("/sys")
READ_ONLY_REASONS = ["Permission denied", "Operation not permitted", "Read-only file system"]
#: What the system says of a path under a regular file (creating the file's name as a folder, or below it).
UNDER_A_FILE_REASONS = ["a file is in the way of a folder", "Not a directory"]
CHEAP_MODEL = Path(__file__).resolve().parents[1] / "sweep" / "models" / "cheap_lag.py"


def write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def a_regular_file(tmp_path):
    path = tmp_path / "notes.txt"
    path.write_text("a file, not a folder\n")
    return path


# ------------------------------------------------------------ OS errors
@pytest.mark.parametrize("where", ["under a regular file", "read-only place"])
def test_simulate_out_that_cannot_be_written(tmp_path, capsys, where):
    model = write(tmp_path, "good.py", GOOD)
    out = a_regular_file(tmp_path) / "out" if where == "under a regular file" else READ_ONLY / "blockrc-out"
    code, stdout, err = run(capsys, "simulate", model, "--out", out)
    assert code == 2
    assert err.startswith("error: cannot write to the output folder\n")
    assert "  option: --out\n" in err and f"  found: {out}\n" in err
    reasons = UNDER_A_FILE_REASONS if where == "under a regular file" else READ_ONLY_REASONS
    assert any(f"  reason: {r}\n" in err for r in reasons), err
    assert "Traceback" not in err and stdout == ""


def test_any_os_error_is_one_line(tmp_path, capsys):
    model = write(tmp_path, "good.py", GOOD)
    target = a_regular_file(tmp_path) / "diagram.svg"
    code, _, err = run(capsys, "draw", model, "-o", target)
    assert code == 2
    assert err == f"error: a file is in the way of a folder: {target.parent}\n"


def test_sweep_export_that_fails_after_the_sweep_says_the_results_are_safe(tmp_path, capsys):
    store = tmp_path / "s.sqlite"
    bad = a_regular_file(tmp_path) / "table.csv"
    args = ["sweep", CHEAP_MODEL, "--param", "gain.K=1,2,3", "--workers", "0", "--store", store, "--no-progress"]
    code, out, err = run(capsys, *args, "--export", bad)
    assert code == 2
    assert "done          3 (3 computed now" in out  # the sweep ran and printed its summary
    assert err.startswith("error: cannot write the exported table\n")
    assert "option: --export" in err and f"found: {bad}" in err
    assert any(f"reason: {r}\n" in err for r in UNDER_A_FILE_REASONS), err
    assert f"results are safe in the store {store}" in err and "--resume" in err
    assert "Traceback" not in err
    with ResultStore(store) as db:
        assert db.count("done") == 3
    good = tmp_path / "table.csv"  # the way out the message gives: nothing is run again
    code, out, _ = run(capsys, *args, "--resume", "--export", good)
    assert code == 0 and "0 computed now, 3 skipped" in out
    with open(good) as fh:
        assert len(list(csv.DictReader(fh))) == 3


# ------------------------------------------------------------ a model that exits
def test_build_that_calls_sys_exit_is_an_error(tmp_path, capsys):
    model = write(tmp_path, "exits.py", "import sys\n\ndef build():\n    sys.exit(0)\n")
    code, out, err = run(capsys, "simulate", model, "--out", tmp_path / "out")
    assert code == 2
    assert err.startswith("error: build() of the model file called sys.exit(0)\n")
    assert f"model: {model}" in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()


def test_model_file_that_exits_while_loading_is_an_error(tmp_path, capsys):
    model = write(tmp_path, "script.py", "import sys\n\ndef build():\n    pass\n\nsys.exit(0)\n")
    code, _, err = run(capsys, "draw", model)
    assert code == 2
    assert err.startswith("error: the model file called sys.exit(0) while loading")
    assert "__main__" in err


def test_a_callback_that_exits_during_the_run_is_an_error(tmp_path, capsys):
    model = write(tmp_path, "exits_later.py", """
        import sys
        from blockrc import Clock, DiagramBuilder, PythonFunction

        def leave(t, u):
            if u[0] > 0.5:
                sys.exit(0)
            return u

        def build():
            b = DiagramBuilder("late")
            c = b.add(Clock("clock"))
            f = b.add(PythonFunction("f", leave))
            b.connect(c.output("y"), f.input("u"))
            b.export_output(f.output("y"), "y")
            return b.build()
        """)
    code, _, err = run(capsys, "simulate", model, "--out", tmp_path / "out")
    assert code == 2
    assert err.startswith("error: the model's code called sys.exit(0) while `blockrc simulate` ran")
    assert "Traceback" not in err


def test_sweep_cells_whose_build_exits_are_failed_cells(tmp_path, capsys):
    model = write(tmp_path, "exits_sometimes.py", f"""
        import sys
        sys.path.insert(0, {str(CHEAP_MODEL.parent)!r})
        from cheap_lag import build as build_lag

        def build(tau_s: float = 0.5):
            if tau_s > 1:
                sys.exit(0)
            return build_lag(tau_s=tau_s)
        """)
    code, out, _ = run(capsys, "sweep", model, "--param", "tau_s=0.5,2", "--metric", "final:y", "--workers", "0",
                       "--store", tmp_path / "s.sqlite", "--no-progress")
    assert code == 1 and "failed        1" in out
    with ResultStore(tmp_path / "s.sqlite") as db:
        (row,) = db.rows("error")
        assert row.params == {"tau_s": 2} and "called sys.exit(0)" in row.error


# ------------------------------------------------------------ Ctrl-C
SLOW_BUILD = """
import time
from pathlib import Path

def build(marker: str = ""):
    Path(marker).write_text("building")
    time.sleep(120)
"""
FAULTY_MODEL = Path(__file__).resolve().parents[1] / "sweep" / "models" / "faulty_lag.py"


def interrupt_when(marker, command, moment_s, repeat=False):
    """Start ``command``, send SIGINT ``moment_s`` after ``marker()`` holds; (exit code, stdout, stderr).

    With ``repeat``, SIGINT is sent again every 2 s until the process ends: a signal
    that lands inside a native solver call is the scheduler's concern
    (docs/guarantees.md, G4), not the command line's.
    """
    proc = subprocess.Popen([sys.executable, "-m", "blockrc.cli", *map(str, command)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        while not marker() and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.02)
        assert marker(), proc.communicate(timeout=5)
        time.sleep(moment_s)
        for _ in range(5 if repeat else 1):
            proc.send_signal(signal.SIGINT)
            try:
                stdout, stderr = proc.communicate(timeout=2 if repeat else 30)
                break
            except subprocess.TimeoutExpired:
                continue
        else:
            stdout, stderr = proc.communicate(timeout=30)
    finally:
        proc.kill()
    return proc.returncode, stdout, stderr


@pytest.mark.timeout(120)
@pytest.mark.parametrize("moment_s", [0.0, 0.3, 1.0])
def test_ctrl_c_exits_130_with_one_line(tmp_path, moment_s):
    model = write(tmp_path, "slow.py", SLOW_BUILD)
    marker = tmp_path / "building"
    code, stdout, stderr = interrupt_when(marker.exists, ["simulate", model, "--marker", marker], moment_s)
    assert (code, stdout, stderr) == (130, "", "interrupted\n")


@pytest.mark.timeout(180)
def test_ctrl_c_during_a_sweep_keeps_the_finished_cells_for_resume(tmp_path):
    store = tmp_path / "s.sqlite"
    command = ["sweep", FAULTY_MODEL, "--param", "variant=" + ",".join(map(str, range(10))), "--sleep-s", "0.3",
               "--workers", "0", "--batch-size", "1", "--store", store, "--no-progress"]
    code, _, stderr = interrupt_when(lambda: _rows(store) >= 2, command, 0.1, repeat=True)
    assert code == 130
    assert stderr == (f"interrupted: the cells finished so far are in {store}; "
                      "run the same command with --resume to continue\n")
    kept = _rows(store)
    assert 2 <= kept < 10
    finished = subprocess.run([sys.executable, "-m", "blockrc.cli", *map(str, command), "--resume"],
                              capture_output=True, text=True, timeout=120)
    assert finished.returncode == 0, finished.stderr  # the lock went away with the interrupted sweep
    assert f"{10 - kept} computed now, {kept} skipped" in finished.stdout
    with ResultStore(store) as db:
        assert [r.computations for r in db.rows()] == [1] * 10


def _rows(store):
    import sqlite3

    try:
        db = sqlite3.connect(store, timeout=5)
        try:
            return db.execute("SELECT COUNT(*) FROM results").fetchone()[0]
        finally:
            db.close()
    except sqlite3.Error:
        return 0


def test_an_interrupt_that_carries_results_writes_them(tmp_path):
    namespace = {}
    exec(textwrap.dedent(GOOD), namespace)
    diagram = namespace["build"]()
    result = simulate(diagram, 0.5)
    interrupt = KeyboardInterrupt()
    interrupt.partial_result = result
    note = interrupted(interrupt, tmp_path, diagram.flat, 2.0).note
    assert note == f"wrote the results up to t = 0.5 s (of 2 s) to {tmp_path / PARTIAL_CSV}"
    with open(tmp_path / PARTIAL_CSV) as fh:
        rows = list(csv.reader(fh))
    assert rows[0][:2] == ["time", "y"] and len(rows) == 1 + len(result.time)
    assert np.allclose([float(r[1]) for r in rows[1:]], np.asarray(result["y"]).reshape(-1))
    assert interrupted(KeyboardInterrupt(), tmp_path / "none", diagram.flat, 2.0).note == "no results were kept"
