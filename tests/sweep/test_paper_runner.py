"""dask_runner plugs the sweep into blockrc.paper.sweep.run_cells: same rows as the sequential runner."""

import pytest

from blockrc.paper import PaperCase
from blockrc.paper.sweep import aggregate_sweep, fig9_cells, run_cells, sequential_runner
from blockrc.paper.dask_runner import dask_runner
from blockrc.sweep import ResultStore, SweepError


@pytest.fixture(scope="module")
def short_case():
    return PaperCase.from_file().with_(cycles=1)


def test_rows_equal_the_sequential_runner_and_the_store_is_reused(tmp_path, short_case):
    cells = fig9_cells(short_case, gammas=[0.0, 0.4], knot_spans=[0.3], draws=2)
    store = tmp_path / "paper.sqlite"
    summaries = []
    runner = dask_runner(store, case=short_case, workers=0, progress=False, on_summary=summaries.append)
    rows = run_cells(cells, runner=runner)
    reference = sequential_runner(cells, short_case, progress=False)
    assert rows == reference
    assert aggregate_sweep(rows) == aggregate_sweep(reference)
    again = run_cells(cells[:3], runner=runner)  # a second call: served from the store
    assert again == reference[:3]
    assert [(s.computed, s.skipped) for s in summaries] == [(8, 0), (0, 3)]
    with ResultStore(store) as db:
        assert db.count() == 8


def test_failed_cells_raise(tmp_path, short_case):
    runner = dask_runner(case=short_case, workers=0, progress=False)
    with pytest.raises(SweepError, match="has no result") as info:
        runner([{"scheme": "rc", "gamma": 0.0, "T": 0.3, "seed": 0}, {"scheme": "rc", "gamma": 0.2, "T": -1.0, "seed": 0}])
    assert "knot span" in info.value.context["hint"]
