"""``blockrc paper``: results.json in the documented format, figures, report, the command."""

import json

from blockrc.cli.main import main
from blockrc.paper import PaperCase
from blockrc.paper.reproduce import CASE_KEYS, SWEEP_KEYS, reproduce

FIGURES = ["fig5_trajectories.png", "fig6_errors_10pct.png", "fig7_rc_last_cycle.png", "fig8_errors_50pct.png",
           "rc_convergence.png"]


def png(path):
    data = path.read_bytes()
    return data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000


def test_reproduce_with_a_small_sweep_writes_every_artefact(tmp_path):
    case = PaperCase.from_file().with_(sweep_gamma=(0.0, 0.5), sweep_T=(0.5,), sweep_draws=1)
    results = reproduce(tmp_path, case=case, progress=False, gammas=(0.0,), seeds=(0,))
    data = json.loads((tmp_path / "results.json").read_text())
    assert list(data) == ["cases", "sweep"]
    assert len(data["cases"]) == 2 and all(list(c) == list(CASE_KEYS) for c in data["cases"])
    assert all(len(c["via_error_per_cycle"]) == 10 and c["T"] == 0.5 for c in data["cases"])
    assert len(data["sweep"]) == 2 * 2 and all(list(r) == list(SWEEP_KEYS) for r in data["sweep"])
    nominal_rc = next(c for c in data["cases"] if c["scheme"] == "rc" and c["gamma"] == 0.0)
    assert nominal_rc["via_error"] < 1e-7
    for name in FIGURES + ["fig9_sweep.png"]:
        assert png(tmp_path / name), name
    report = (tmp_path / "report.md").read_text()
    assert "| pass |" in report and "FAIL" not in report
    assert "(b) repetitive control" in report and "![Fig. 9." in report
    assert results.files["fig9"].name == "fig9_sweep.png"


def test_blockrc_paper_quick_runs_the_table_of_cases(tmp_path, capsys):
    """Reproduction: `blockrc paper --quick` (30 runs, no sweep)."""
    assert main(["paper", "--quick", "--no-progress", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "PID max err" in out and "FAIL" not in out and out.count("pass ") == 3
    data = json.loads((tmp_path / "results.json").read_text())
    assert data["sweep"] == []
    cases = data["cases"]
    assert len(cases) == 30
    assert {(c["scheme"], c["gamma"], c["seed"]) for c in cases} == {
        (s, g, k) for s in ("pid", "rc") for g in (0.0, 0.1, 0.5) for k in range(5)}
    for name in FIGURES:
        assert png(tmp_path / name), name
    assert not (tmp_path / "fig9_sweep.png").exists()
    assert "Skipped (`--quick`)" in (tmp_path / "report.md").read_text()


def test_blockrc_paper_rejects_model_options(capsys):
    assert main(["paper", "--gamma", "0.1"]) == 2
    assert "unrecognized arguments" in capsys.readouterr().err
