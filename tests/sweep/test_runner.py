"""Running sweeps: in-process and on a real 2-worker LocalCluster, with resume."""

import numpy as np
import pytest

from blockrc.sweep import ModelFileTarget, ParameterGrid, ResultStore, StoreError, run_sweep
from blockrc.sweep.target import run_group_task

TAUS = [0.2, 0.5, 1.0]
GAINS = [0.5, 1.0, 2.0, 3.0]


def expected_final(cell):
    return cell["gain.K"] * (1.0 - np.exp(-1.0 / cell["tau_s"]))


def check_store(path, n):
    with ResultStore(path) as store:
        rows = list(store.rows())
        assert len(rows) == n == store.count()
        for row in rows:
            assert row.metrics["final:y"] == pytest.approx(expected_final(row.params), rel=1e-6)
            assert row.computations == 1
        return rows


def test_in_process_sweep_then_resume_skips_everything(tmp_path, cheap_model):
    target = ModelFileTarget(cheap_model)
    grid = ParameterGrid({"tau_s": TAUS, "gain.K": GAINS})
    summary = run_sweep(target, grid, tmp_path / "s.sqlite", workers=0, progress=False, batch_size=3)
    assert (summary.cells, summary.computed, summary.skipped, summary.failed) == (12, 12, 0, 0)
    assert summary.cluster is None and summary.groups == 6  # 3 structures x 4 cells in groups of 3
    first = {r.key: r.computed_at for r in check_store(tmp_path / "s.sqlite", 12)}
    again = run_sweep(target, grid, tmp_path / "s.sqlite", workers=0, progress=False, resume=True)
    assert (again.computed, again.skipped, again.done) == (0, 12, 12)
    assert {r.key: r.computed_at for r in check_store(tmp_path / "s.sqlite", 12)} == first
    with pytest.raises(StoreError, match="already holds 12 results"):
        run_sweep(target, grid, tmp_path / "s.sqlite", workers=0, progress=False)


def test_failed_cells_are_stored_and_retried_on_resume(tmp_path, cheap_model):
    target = ModelFileTarget(cheap_model)
    bad = ParameterGrid({"tau_s": [0.5], "gain.K": [1.0, float(2)], "u": ["1", "oops"]})
    summary = run_sweep(target, bad, tmp_path / "s.sqlite", workers=0, progress=False)
    assert (summary.computed, summary.failed) == (4, 2)
    with ResultStore(tmp_path / "s.sqlite") as store:
        errors = list(store.rows("error"))
        assert len(errors) == 2 and all("oops" in r.error for r in errors)
    retried = run_sweep(target, bad, tmp_path / "s.sqlite", workers=0, progress=False, resume=True)
    assert (retried.skipped, retried.computed, retried.failed) == (2, 2, 2)
    with ResultStore(tmp_path / "s.sqlite") as store:
        assert {r.computations for r in store.rows("error")} == {2}


def test_local_cluster_with_two_workers(tmp_path, cheap_model):
    target = ModelFileTarget(cheap_model, ["final:y"])
    grid = ParameterGrid({"tau_s": TAUS, "gain.K": GAINS})
    summary = run_sweep(target, grid, tmp_path / "d.sqlite", workers=2, progress=False, batch_size=2)
    assert summary.cluster is not None and summary.cluster.local and summary.cluster.workers == 2
    assert summary.cluster.start_s > 0 and summary.wall_s > 0
    assert (summary.cells, summary.computed, summary.failed, summary.groups) == (12, 12, 0, 6)
    rows = check_store(tmp_path / "d.sqlite", 12)
    assert all(not r.worker.endswith(f":{__import__('os').getpid()}") for r in rows)  # ran on the workers
    assert "LocalCluster" in summary.format() and "cluster start" in summary.format()


def test_run_group_task_is_a_plain_function(cheap_model):
    target = ModelFileTarget(cheap_model)
    (outcome,) = run_group_task(target, (("tau_s", 0.5),), [{"tau_s": 0.5, "gain.K": 2.0}])
    assert outcome.ok and outcome.metrics["final:y"] == pytest.approx(2 * (1 - np.exp(-2.0)), rel=1e-6)


def test_a_cell_listed_twice_runs_once_and_is_counted_once(tmp_path, cheap_model):
    target = ModelFileTarget(cheap_model)
    cells = [{"tau_s": 0.5, "gain.K": 1.0}, {"tau_s": 0.5, "gain.K": 2.0}, {"gain.K": 1.0, "tau_s": 0.5}]
    summary = run_sweep(target, cells, tmp_path / "s.sqlite", workers=0, progress=False)
    assert (summary.cells, summary.repeated, summary.computed, summary.done) == (2, 1, 2, 2)
    assert "repeated" in summary.format()
    check_store(tmp_path / "s.sqlite", 2)  # computations == 1 for each


def test_a_sample_that_draws_a_cell_twice_runs_it_once(tmp_path, cheap_model):
    from blockrc.sweep import ParameterSample

    sample = ParameterSample({"gain.K": [1.0, 2.0]}, size=12, seed=3, fixed={"tau_s": 0.5})
    distinct = {tuple(sorted(c.items())) for c in sample}
    assert len(distinct) == 2
    summary = run_sweep(ModelFileTarget(cheap_model), sample, tmp_path / "s.sqlite", workers=0, progress=False)
    assert (summary.cells, summary.repeated, summary.computed) == (2, 10, 2)
    check_store(tmp_path / "s.sqlite", 2)
