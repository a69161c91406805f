"""Model files of the paper's figures: each builds, simulates, draws, and means what it says."""

from pathlib import Path

import numpy as np
import pytest

from blockrc import simulate
from blockrc.cli.main import main
from blockrc.model_file import load_model
from blockrc.drawing import to_graphviz
from blockrc.errors import BlockrcError
from blockrc.paper import PaperCase
from blockrc.paper.runs import PAPER_OPTIONS, run_case

MODELS = Path(__file__).resolve().parents[2] / "models"
FIGURE_MODELS = ["fig1_feedback_linearization", "fig2_rc", "fig3_discrete_loop", "fig4_arm_inverse_dynamics"]


def model(name):
    return load_model(MODELS / f"{name}.py")


@pytest.mark.parametrize("name", FIGURE_MODELS)
def test_each_figure_model_builds_simulates_one_cycle_and_draws_with_clusters(name):
    m = model(name)
    diagram = m.build()
    assert m.stop_time and m.signals
    result = simulate(diagram, 4.5)
    for signal in m.signals:
        assert np.all(np.isfinite(result[signal]))
    source = to_graphviz(diagram).source
    assert ("cluster" in source) == (name != "fig3_discrete_loop")  # fig. 3 is one flat discrete loop


def test_fig1_output_follows_the_generated_spline_with_all_derivatives_from_the_generator():
    m = model("fig1_feedback_linearization")
    for online in (False, True):
        result = simulate(m.build({"online": online}), 9.0, rtol=1e-11, atol=1e-12)
        t = np.linspace(0.0, 9.0, 721)
        assert np.max(np.abs(result.sample("y", t) - result.sample("y_ref", t))) < 1e-9
    # offline control points: the output passes through the via-points
    t_k = np.arange(18) * 0.5
    via = np.tile(m.module.VIA_POINTS[0], 2)
    assert np.max(np.abs(result.sample("y", t_k)[:, 0] - via)) > 1e-3  # online FIR (r = 4) misses them a little
    offline = simulate(m.build(), 9.0, rtol=1e-11, atol=1e-12)
    assert np.max(np.abs(offline.sample("y", t_k)[:, 0] - via)) < 1e-8


def test_fig1_tracking_and_linearizing_laws_are_separate_blocks():
    names = {leaf.path for leaf in model("fig1_feedback_linearization").build().flat.leaves}
    assert {"fig1_feedback_linearization/feedback_linearization/tracking_law_eq9",
            "fig1_feedback_linearization/feedback_linearization/linearizing_law_eq8"} <= names


def test_fig2_equals_the_paper_rc_scheme_and_names_a_missing_fmu_plant():
    m = model("fig2_rc")
    case = PaperCase.from_file()
    result = simulate(m.build({"gamma": 0.1, "seed": 3}), 45.0, options=PAPER_OPTIONS)
    run, reference = run_case(case, "rc", 0.1, 3, keep_result=True)
    t = np.linspace(40.0, 45.0, 101)
    np.testing.assert_allclose(result.sample("q", t), reference.sample("q", t), rtol=0, atol=1e-12)
    with pytest.raises(BlockrcError, match=r"FMU file not found(.|\n)*fmu: no_such_arm.fmu(.|\n)*model: "):
        m.build({"plant": Path("no_such_arm.fmu")})  # tests/fmi/test_import_arm.py runs real arm FMUs in it


def test_fig3_discrete_loop_matches_the_continuous_rc_on_the_exact_frictionless_arm():
    """The analysis model of Fig. 3 is the continuous scheme of Fig. 2 seen at the via-points."""
    case = PaperCase.from_file().without_friction()
    _, continuous = run_case(case, "rc", 0.0, 0, keep_result=True)
    discrete = simulate(model("fig3_discrete_loop").build({"rc_on_cycle": case.rc_on_cycle}), 45.0)
    t_k = np.arange(case.cycles * case.n_points) * case.knot_span_s
    e_continuous = np.tile(case.via_points.T, (case.cycles, 1)) - continuous.sample("q", t_k)
    e_discrete = discrete.sample("e", t_k + case.knot_span_s / 2)
    settled = slice(2 * case.n_points, None)  # P(z) starts at rest; its transient is over after 3 samples
    np.testing.assert_allclose(e_discrete[settled], e_continuous[settled], rtol=0, atol=1e-8)
    assert np.max(np.abs(e_discrete[-case.n_points:])) < 1e-9


def test_fig4_exact_model_on_the_frictionless_arm_tracks_to_1e9():
    result = simulate(model("fig4_arm_inverse_dynamics").build({"friction": False, "law": "pid"}), 45.0, options=PAPER_OPTIONS)
    t = np.linspace(0.0, 45.0, 3601)
    assert np.max(np.abs(result.sample("q", t) - result.sample("q_ref", t))) < 1e-9


@pytest.mark.parametrize("name", FIGURE_MODELS)
def test_blockrc_simulate_runs_each_model(name, tmp_path, capsys):
    path = str(MODELS / f"{name}.py")
    assert main(["simulate", path, "--stop-time", "1", "--out", str(tmp_path), "--no-progress"]) == 0
    assert (tmp_path / "results.csv").exists() and (tmp_path / "plot.png").exists()
    capsys.readouterr()


@pytest.mark.needs_program("dot")
@pytest.mark.parametrize("name", FIGURE_MODELS)
def test_blockrc_draw_draws_each_model(name, tmp_path, capsys):
    assert main(["draw", str(MODELS / f"{name}.py"), "-o", str(tmp_path / "d.svg")]) == 0
    assert (tmp_path / "d.svg").read_text().startswith("<?xml")
    capsys.readouterr()
