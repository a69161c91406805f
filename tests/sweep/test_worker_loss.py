"""A cell that kills its worker costs only itself: a real 2-worker LocalCluster, cells that os._exit."""

from pathlib import Path

import numpy as np
import pytest

from blockrc.sweep import ModelFileTarget, ParameterGrid, ResultStore, run_sweep
from blockrc.sweep.lost_cells import DEFAULT_WORKER_RETRIES

CRASHING_MODEL = Path(__file__).resolve().parent / "models" / "faulty_lag.py"
CRASHING = {7, 23}
N_CELLS = 40


def expected_final(variant):
    tau = 0.2 + 0.01 * variant
    return 1.0 - np.exp(-1.0 / tau)


@pytest.mark.timeout(300)
def test_crashing_cells_fail_alone_and_healthy_cells_finish_in_the_same_run(tmp_path):
    target = ModelFileTarget(CRASHING_MODEL, ["final:y"],
                             fixed_options={"crash_variants": ",".join(map(str, sorted(CRASHING)))})
    grid = ParameterGrid({"variant": list(range(N_CELLS))})  # the first cell (validated in the driver) is healthy
    summary = run_sweep(target, grid, tmp_path / "s.sqlite", workers=2, progress=False)

    assert summary.cells == N_CELLS and summary.skipped == 0
    assert summary.failed == len(CRASHING) and summary.worker_deaths == len(CRASHING)
    assert summary.done == N_CELLS - len(CRASHING)
    assert summary.rerun >= len(CRASHING)  # the crashing cells, and whatever was lost with their workers
    assert "lost workers" in summary.format()
    with ResultStore(tmp_path / "s.sqlite") as store:
        assert store.count() == N_CELLS
        done = list(store.rows("done"))
        failed = list(store.rows("error"))
    assert {r.params["variant"] for r in done} == set(range(N_CELLS)) - CRASHING
    for row in done:
        assert row.computations == 1
        assert row.metrics["final:y"] == pytest.approx(expected_final(row.params["variant"]), rel=1e-6)
    assert {r.params["variant"] for r in failed} == CRASHING
    for row in failed:
        assert row.error.startswith("worker died while running this cell")
        assert f"({1 + DEFAULT_WORKER_RETRIES} tries alone" in row.error and "KilledWorker" in row.error
        assert row.computations == 1


@pytest.mark.timeout(300)
def test_a_resume_retries_the_cells_whose_worker_died(tmp_path):
    store = tmp_path / "s.sqlite"
    options = {"crash_variants": "3"}
    grid = ParameterGrid({"variant": list(range(6))})
    first = run_sweep(ModelFileTarget(CRASHING_MODEL, ["final:y"], fixed_options=options), grid, store,
                      workers=2, progress=False, worker_retries=0)
    assert (first.done, first.failed, first.worker_deaths) == (5, 1, 1)
    with ResultStore(store) as db:
        (row,) = db.rows("error")
        assert "(1 try alone" in row.error
    again = run_sweep(ModelFileTarget(CRASHING_MODEL, ["final:y"], fixed_options=options), grid, store,
                      workers=1, progress=False, worker_retries=0, resume=True)
    assert (again.skipped, again.computed, again.failed) == (5, 1, 1)
    with ResultStore(store) as db:
        (row,) = db.rows("error")
        assert row.computations == 2
