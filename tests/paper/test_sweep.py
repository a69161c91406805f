"""Fig. 9 sweep: cells, one run per cell, the pluggable runner, the maxima."""

import pytest

from blockrc.errors import ParameterError
from blockrc.paper import PaperCase
from blockrc.paper.runs import run_case
from blockrc.paper.sweep import aggregate_sweep, fig9_cells, run_cell, run_cells, sequential_runner


@pytest.fixture(scope="module")
def case():
    return PaperCase.from_file()


def test_the_case_file_grid_has_770_cells_in_structure_order(case):
    cells = fig9_cells(case)
    assert len(cells) == 2 * 11 * 7 * 5
    assert cells[0] == {"scheme": "pid", "gamma": 0.0, "T": 0.2, "seed": 0}
    assert {c["T"] for c in cells} == set(case.sweep_T) and {c["seed"] for c in cells} == set(range(5))
    first_change = next(i for i, c in enumerate(cells) if c["T"] != 0.2)
    assert first_change == 2 * 11 * 5  # T varies slowest
    assert len({tuple(sorted(c.items())) for c in cells}) == len(cells)


@pytest.mark.parametrize("kwargs, match", [({"draws": 0}, "draws"), ({"gammas": []}, "at least one"),
                                           ({"schemes": ["ilc"]}, "unknown scheme")])
def test_bad_grids_are_rejected(case, kwargs, match):
    with pytest.raises(ParameterError, match=match):
        fig9_cells(case, **kwargs)


def test_run_cell_equals_run_case_at_that_knot_span(case):
    cell = {"scheme": "rc", "gamma": 0.3, "T": 0.3, "seed": 4}
    row = run_cell(cell, case)
    direct, _ = run_case(case.with_knot_span(0.3), "rc", 0.3, 4)
    assert {k: row[k] for k in cell} == cell
    assert row["max_error"] == direct.metrics.max_error and row["via_error"] == direct.metrics.via_error
    assert row["via_error_per_cycle"] == list(direct.metrics.via_error_per_cycle)
    assert all(type(v) is float for v in row["via_error_per_cycle"])


def test_run_cell_names_a_missing_key_and_a_bad_seed(case):
    with pytest.raises(ParameterError, match=r"missing keys(.|\n)*found: T, gamma, scheme"):
        run_cell({"scheme": "pid", "gamma": 0.1, "T": 0.5}, case)
    with pytest.raises(ParameterError, match="seed must be an integer"):
        run_cell({"scheme": "pid", "gamma": 0.1, "T": 0.5, "seed": 1.5}, case)


def test_a_plugged_runner_is_used_and_its_rows_are_checked(case):
    cells = fig9_cells(case, gammas=[0.2], knot_spans=[0.4], draws=2, schemes=["pid"])
    calls = []

    def local_runner(cs):  # a parallel runner would compute the cells elsewhere
        calls.append(len(cs))
        return [run_cell(c, case) for c in cs]

    rows = run_cells(cells, runner=local_runner)
    assert calls == [2] and [r["seed"] for r in rows] == [0, 1]
    assert rows == sequential_runner(cells, case, progress=False)
    with pytest.raises(ParameterError, match="wrong number of rows"):
        run_cells(cells, runner=lambda cs: rows[:1])
    with pytest.raises(ParameterError, match="another cell"):
        run_cells(cells, runner=lambda cs: rows[::-1])


def test_aggregate_takes_the_maximum_over_the_draws():
    rows = [
        {"scheme": "rc", "gamma": 0.1, "T": 0.5, "seed": s, "max_error": e, "via_error": v}
        for s, e, v in [(0, 1e-3, 5e-8), (1, 4e-3, 1e-9), (2, 2e-3, 7e-8)]
    ] + [{"scheme": "pid", "gamma": 0.1, "T": 0.5, "seed": 0, "max_error": 9e-3, "via_error": 8e-3}]
    out = aggregate_sweep(rows)
    assert out == [
        {"scheme": "pid", "gamma": 0.1, "T": 0.5, "max_error": 9e-3, "via_error": 8e-3},
        {"scheme": "rc", "gamma": 0.1, "T": 0.5, "max_error": 4e-3, "via_error": 7e-8},
    ]


def test_shorter_knot_spans_and_larger_uncertainty_hurt_pid_more_than_rc(case):
    """The paper's reading of Fig. 9 on a 2 x 2 corner of the grid (one draw)."""
    cells = fig9_cells(case, gammas=[0.0, 0.5], knot_spans=[0.2, 0.5], draws=1)
    sweep = {(r["scheme"], r["gamma"], r["T"]): r["max_error"] for r in aggregate_sweep(run_cells(cells, case=case))}
    assert sweep[("pid", 0.5, 0.2)] > sweep[("pid", 0.5, 0.5)] > sweep[("pid", 0.0, 0.5)]
    for key in [(0.0, 0.2), (0.5, 0.2), (0.0, 0.5), (0.5, 0.5)]:
        assert sweep[("rc", *key)] < sweep[("pid", *key)]
    assert sweep[("pid", 0.5, 0.2)] / sweep[("rc", 0.5, 0.2)] > 5
