"""The paper target: the Fig. 9 grid, and runs identical to run_case with one diagram per (scheme, T)."""

import pytest

from blockrc.errors import ParameterError
from blockrc.paper import PaperCase
from blockrc.paper.sweep import fig9_cells, run_cell
from blockrc.paper.sweep_target import PaperTarget
from blockrc.sweep.target import diagram_builds


@pytest.fixture(scope="module")
def short_case():
    """The case file's case over 2 cycles (cheap; the metrics are those of cycle 2)."""
    return PaperCase.from_file().with_(cycles=2)


def test_fig9_grid_is_the_case_files():
    case = PaperCase.from_file()
    cells = list(fig9_cells(case))
    assert len(cells) == 770 == 2 * 11 * 7 * 5
    assert {c["scheme"] for c in cells} == {"pid", "rc"}
    assert sorted({c["gamma"] for c in cells}) == list(case.sweep_gamma)
    assert sorted({c["T"] for c in cells}) == list(case.sweep_T)
    assert sorted({c["seed"] for c in cells}) == [0, 1, 2, 3, 4]
    # the structure (scheme, T) is outermost: 14 runs of equal structure
    target = PaperTarget(case)
    changes = sum(1 for a, b in zip(cells, cells[1:]) if target.structure_key(a) != target.structure_key(b))
    assert changes == 13


def test_cells_match_run_case_exactly_and_share_one_diagram(short_case):
    target = PaperTarget(short_case)
    cells = [{"scheme": "pid", "T": 0.35, "gamma": g, "seed": s} for g, s in ((0.0, 0), (0.3, 1), (0.5, 4))]
    before = diagram_builds()
    outcomes = target.run_group(("pid", 0.35), cells)
    assert diagram_builds() == before + 1
    for cell, outcome in zip(cells, outcomes):
        assert outcome.ok, outcome.error
        reference = run_cell(cell, short_case)  # builds its own diagram with the drawn model
        assert outcome.metrics["max_error"] == reference["max_error"]
        assert outcome.metrics["via_error"] == reference["via_error"]
        assert outcome.metrics["via_error_per_cycle"] == reference["via_error_per_cycle"]
    # the draws differ, so the errors do
    assert len({o.metrics["max_error"] for o in outcomes}) == 3
    target.run_group(("pid", 0.35), cells[:1])
    assert diagram_builds() == before + 1  # cached in this process


def test_knot_span_changes_the_period():
    case = PaperCase.from_file().with_knot_span(0.2)
    assert case.knot_span_s == 0.2 and case.period_s == pytest.approx(9 * 0.2)
    with pytest.raises(ParameterError):
        case.with_knot_span(0.0)


def test_bad_cells_are_rejected():
    target = PaperTarget()
    with pytest.raises(ParameterError, match="unknown scheme"):
        target.validate({"scheme": "lqr", "gamma": 0.1, "T": 0.5, "seed": 0})
    with pytest.raises(ParameterError, match="needs scheme, gamma, T and seed"):
        target.validate({"scheme": "rc", "gamma": 0.1})
    with pytest.raises(ParameterError, match="gamma must be in"):
        target.validate({"scheme": "rc", "gamma": 1.5, "T": 0.5, "seed": 0})
    with pytest.raises(ParameterError, match="unknown scheme"):
        fig9_cells(schemes=["pd"])
