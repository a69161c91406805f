"""`blockrc sweep`: output, export, errors; SIGKILL and resume; a separately started scheduler."""

import csv
import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from blockrc.cli.main import COMMANDS, main
from blockrc.sweep import ResultStore

TIMEOUT_S = 60


def sweep_command(*args):
    return [sys.executable, "-m", "blockrc.cli", "sweep", *map(str, args)]


def test_registered():
    assert COMMANDS["sweep"] == "blockrc.cli.sweep"


def test_model_sweep_prints_summary_and_exports(tmp_path, cheap_model, capsys):
    store = tmp_path / "m.sqlite"
    code = main(["sweep", str(cheap_model), "--param", "tau_s=0.25,0.5", "--param", "gain.K=1,2,3",
                 "--metric", "final:y", "--metric", "max_abs:gain.y", "--workers", "0", "--store", str(store),
                 "--export", str(tmp_path / "all.csv"), "--export", str(tmp_path / "max.json"),
                 "--max-over", "gain.K", "--no-progress", "--u", "2"])
    out = capsys.readouterr().out
    assert code == 0, out
    assert "cells         6" in out and "done          6" in out and "in-process" in out and "wall time" in out
    with open(tmp_path / "all.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [(r["tau_s"], r["count"]) for r in rows] == [("0.25", "3"), ("0.5", "3")]  # --max-over: every export
    table = json.loads((tmp_path / "max.json").read_text())["rows"]
    assert [(r["tau_s"], r["count"]) for r in table] == [(0.25, 3), (0.5, 3)]
    for r in table:  # u = 2 (a fixed build option), max over K = 3
        assert r["final:y"] == pytest.approx(3 * 2 * (1 - np.exp(-1 / r["tau_s"])), rel=1e-6)
        assert r["max_abs:gain.y"] == 6.0


def test_export_without_aggregation(tmp_path, cheap_model, capsys):
    code = main(["sweep", str(cheap_model), "--param", "gain.K=1,2", "--workers", "0", "--store",
                 str(tmp_path / "s.sqlite"), "--export", str(tmp_path / "t.csv"), "--no-progress"])
    assert code == 0
    with open(tmp_path / "t.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert [float(r["gain.K"]) for r in rows] == [1.0, 2.0]
    assert float(rows[1]["final:y"]) == pytest.approx(2 * (1 - np.exp(-2.0)), rel=1e-6)


@pytest.mark.parametrize(
    "args, message",
    [
        ([], "give a model file or --paper-fig9"),
        (["MODEL"], "nothing to sweep"),
        (["MODEL", "--param", "gain.K=0:1"], "a range LOW:HIGH needs --sample N"),
        (["MODEL", "--param", "gain.K=1", "--param", "gain.K=2"], "parameter swept twice"),
        (["MODEL", "--param", "nope.K=1,2"], "no leaf block at this path"),
        (["MODEL", "--param", "gain.Q=1,2"], "no such parameter"),
        (["MODEL", "--param", "speed=1,2"], "unknown option"),
        (["MODEL", "--param", "gain.K=1", "--metric", "final:zz"], "unknown signal\n  signal: 'zz'"),
        (["MODEL", "--param", "gain.K=1", "--metric", "final:gain.zz"], "unknown signal\n  signal: 'gain.zz'"),
        (["MODEL", "--param", "gain.K=1", "--gammas", "0.1"], "option only for --paper-fig9"),
        (["--paper-fig9", "--param", "gain.K=1"], "--paper-fig9 takes no model file"),
        (["--paper-fig9", "--schemes", "lqr"], "unknown scheme"),
    ],
)
def test_usage_errors(args, message, tmp_path, cheap_model, capsys):
    args = [str(cheap_model) if a == "MODEL" else a for a in args]
    code = main(["sweep", *args, "--workers", "0", "--store", str(tmp_path / "e.sqlite"), "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2
    assert "error:" in err and any(m in err for m in message.split("|")), err


def test_existing_store_needs_resume(tmp_path, cheap_model, capsys):
    args = ["sweep", str(cheap_model), "--param", "gain.K=1", "--workers", "0", "--store", str(tmp_path / "s.sqlite"),
            "--no-progress"]
    assert main(args) == 0
    assert main(args) == 2
    assert "pass --resume" in capsys.readouterr().err
    assert main(args + ["--resume"]) == 0
    assert "skipped as already stored" in capsys.readouterr().out


def test_paper_sweep_small_grid(tmp_path, capsys):
    code = main(["sweep", "--paper-fig9", "--gammas", "0,0.5", "--spans", "0.5", "--draws", "2", "--cycles", "1",
                 "--workers", "0", "--store", str(tmp_path / "p.sqlite"), "--export", str(tmp_path / "p.json"),
                 "--no-progress"])
    assert code == 0
    rows = json.loads((tmp_path / "p.json").read_text())["rows"]
    assert sorted((r["scheme"], r["gamma"]) for r in rows) == [("pid", 0.0), ("pid", 0.5), ("rc", 0.0), ("rc", 0.5)]
    assert all(r["count"] == 2 and r["T"] == 0.5 and r["max_error"] >= r["via_error"] > 0 for r in rows)
    by = {(r["scheme"], r["gamma"]): r for r in rows}
    assert by[("pid", 0.5)]["max_error"] > by[("pid", 0.0)]["max_error"]  # uncertainty hurts
    capsys.readouterr()
    code = main(["sweep", "--paper-fig9", "--gammas", "0,0.5", "--spans", "0.5", "--draws", "3", "--cycles", "1",
                 "--workers", "0", "--store", str(tmp_path / "p.sqlite"), "--resume", "--no-progress"])
    assert code == 0
    assert "4 computed now, 8 skipped" in capsys.readouterr().out  # the third draw only


def _rows(store):
    db = sqlite3.connect(store, timeout=10)
    try:
        return {k: (t, n) for k, t, n in db.execute("SELECT key, computed_at, computations FROM results")}
    except sqlite3.OperationalError:  # the table is not created yet
        return {}
    finally:
        db.close()


def test_sigkill_then_resume_recomputes_only_missing_cells(tmp_path, cheap_model):
    store = tmp_path / "k.sqlite"
    taus = ",".join(str(0.1 * i) for i in range(1, 11))
    gains = ",".join(str(k) for k in range(1, 16))
    args = [cheap_model, "--param", f"tau_s={taus}", "--param", f"gain.K={gains}", "--workers", "1",
            "--batch-size", "1", "--store", store, "--no-progress"]
    proc = subprocess.Popen(sweep_command(*args), start_new_session=True, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + TIMEOUT_S
        while time.monotonic() < deadline and len(_rows(store)) < 10 and proc.poll() is None:
            time.sleep(0.02)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the sweep and its Dask workers, all in its own session
        proc.wait(timeout=10)
    assert proc.returncode == -signal.SIGKILL
    before = _rows(store)
    assert 10 <= len(before) < 150, f"kill came too late: {len(before)} rows"

    done = subprocess.run(sweep_command(*args, "--resume"), capture_output=True, text=True, timeout=TIMEOUT_S)
    assert done.returncode == 0, done.stderr
    assert "skipped as already stored" in done.stdout
    assert f"{150 - len(before)} computed now, {len(before)} skipped" in done.stdout
    after = _rows(store)
    assert len(after) == 150
    assert all(after[k] == before[k] for k in before)  # same computed_at: not recomputed
    assert {n for _, n in after.values()} == {1}  # every cell computed exactly once
    with ResultStore(store) as db:
        for row in db.rows():
            expected = row.params["gain.K"] * (1 - np.exp(-1.0 / row.params["tau_s"]))
            assert row.metrics["final:y"] == pytest.approx(expected, rel=1e-6)


def test_separately_started_scheduler_and_worker(tmp_path, cheap_model):
    scheduler_file = tmp_path / "scheduler.json"
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[2])}
    scheduler = subprocess.Popen(
        ["dask", "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
         "--scheduler-file", str(scheduler_file)],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env, start_new_session=True,
    )
    worker = None
    try:
        deadline = time.monotonic() + TIMEOUT_S
        while not scheduler_file.exists() and time.monotonic() < deadline:
            time.sleep(0.05)
        address = json.loads(scheduler_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        worker = subprocess.Popen(
            ["dask", "worker", address, "--nworkers", "1", "--nthreads", "1", "--no-dashboard",
             "--host", "127.0.0.1"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env, start_new_session=True,
        )
        store = tmp_path / "s.sqlite"
        run = subprocess.run(
            sweep_command(cheap_model, "--param", "tau_s=0.25,0.5", "--param", "gain.K=1,2,3", "--scheduler", address,
                          "--store", store, "--no-progress"),
            capture_output=True, text=True, timeout=TIMEOUT_S,
        )
        assert run.returncode == 0, run.stderr
        assert f"scheduler {address}, 1 worker(s)" in run.stdout
        with ResultStore(store) as db:
            rows = list(db.rows())
        assert len(rows) == 6
        assert all(r.worker and not r.worker.endswith(f":{os.getpid()}") for r in rows)
        for r in rows:
            assert r.metrics["final:y"] == pytest.approx(r.params["gain.K"] * (1 - np.exp(-1 / r.params["tau_s"])),
                                                         rel=1e-6)
    finally:
        for proc in (worker, scheduler):
            if proc is not None:
                os.killpg(proc.pid, signal.SIGTERM)
        for proc in (worker, scheduler):
            if proc is not None:
                try:
                    proc.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    os.killpg(proc.pid, signal.SIGKILL)
                    proc.wait(timeout=5)


def test_random_sample_of_a_range(tmp_path, cheap_model, capsys):
    store = tmp_path / "r.sqlite"
    code = main(["sweep", str(cheap_model), "--param", "gain.K=0.5:2", "--param", "tau_s=0.25,0.5", "--sample", "5",
                 "--sample-seed", "3", "--workers", "0", "--store", str(store), "--no-progress"])
    assert code == 0
    with ResultStore(store) as db:
        rows = list(db.rows())
    assert len(rows) == 5 and len({r.params["gain.K"] for r in rows}) == 5
    for r in rows:
        assert 0.5 <= r.params["gain.K"] <= 2 and r.params["tau_s"] in (0.25, 0.5)
        expected = r.params["gain.K"] * (1 - np.exp(-1 / r.params["tau_s"]))
        assert r.metrics["final:y"] == pytest.approx(expected, rel=1e-6)


def test_resume_with_another_target_names_the_difference(tmp_path, cheap_model, capsys):
    args = ["sweep", str(cheap_model), "--param", "gain.K=1", "--workers", "0", "--store", str(tmp_path / "s.sqlite"),
            "--no-progress"]
    assert main(args) == 0
    assert main(args + ["--resume", "--stop-time", "2"]) == 2
    err = capsys.readouterr().err
    assert "different sweep target" in err and "stop_time" in err
