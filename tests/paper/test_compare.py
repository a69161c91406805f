"""The fast path (whole run compiled to C) against the CVODES reference, on a subset of cases and cells."""

import json

import pytest

from blockrc.errors import ParameterError
from blockrc.paper import PaperCase
from blockrc.paper.compare import AGREEMENT_RAD, compare_rows
from blockrc.paper.reproduce import reproduce
from blockrc.paper.runs import FAST_OPTIONS, PAPER_OPTIONS
from blockrc.paper.dask_runner import dask_runner


def test_fast_and_reference_paths_agree_within_1e_6_on_cases_and_sweep_cells(tmp_path):
    case = PaperCase.from_file().with_(sweep_gamma=(0.25,), sweep_T=(0.3, 0.5), sweep_draws=1)
    fast = dask_runner(case=case, options=FAST_OPTIONS, workers=0, progress=False)
    reference = dask_runner(case=case, options=PAPER_OPTIONS, workers=0, progress=False)
    results = reproduce(tmp_path, case=case, runner=fast, options=FAST_OPTIONS, reference=reference,
                        progress=False, gammas=(0.5,), seeds=(1,))
    c = results.comparison
    assert c is not None and c.cells == 2 + 4  # rc/pid at gamma 0.5; rc/pid x T 0.3, 0.5 at gamma 0.25
    assert c.agree and c.largest < AGREEMENT_RAD
    assert c.largest > 0  # two different integrators: not the same numbers
    assert set(c.max_difference) == {"max_error", "via_error", "via_error_per_cycle"}
    report = (tmp_path / "report.md").read_text()
    assert "## Against the reference path" in report and "RK4" in report
    data = json.loads((tmp_path / "results.json").read_text())
    assert list(data) == ["cases", "sweep"] and len(data["sweep"]) == 4


def test_compare_rows_names_a_disagreement_and_rejects_other_cells():
    row = {"scheme": "rc", "gamma": 0.5, "T": 0.5, "seed": 1, "max_error": 1e-3, "via_error": 1e-4,
           "via_error_per_cycle": [1e-3, 1e-4]}
    off = {**row, "via_error_per_cycle": [1e-3, 1e-4 + 3e-6]}
    c = compare_rows([row], [off])
    assert not c.agree and c.worst["metric"] == "via_error_per_cycle"
    assert c.max_difference["via_error_per_cycle"] == pytest.approx(3e-6)
    assert "DIFFER" in c.format()
    with pytest.raises(ParameterError, match="not the same cells"):
        compare_rows([row], [{**row, "seed": 2}])
