"""Fig. 4 loop: exact linearization on the frictionless arm, replaceable plant."""

import numpy as np
import pytest

from blockrc import DiagramBuilder, SequenceSource, simulate
from blockrc.errors import DiagramError
from blockrc.blocks import Gain
from blockrc.paper import PaperCase, arm_loop, rc_scheme
from blockrc.paper.loops import initial_arm_state
from blockrc.paper.runs import PAPER_OPTIONS
from blockrc.robots.blocks import TwoLinkArm
from blockrc.splines import periodic_bspline


def fed_loop(case, law, plant=None):
    """arm_loop fed with the exact control points (no learning)."""
    hold = case.hold_sequence(case.exact_control_points)
    b = DiagramBuilder("fed")
    src = b.add(SequenceSource("control_points", hold, case.knot_span_s))
    loop = b.add(arm_loop(case, case.plant.with_uncertainty(0.0, 0), law, hold, plant=plant))
    b.connect(src.output("y"), loop.input("p"))
    for name in loop.output_names:
        b.export_output(loop.output(name), name)
    return b.build()


@pytest.mark.parametrize("law", ["pd", "pid"])
def test_frictionless_arm_with_the_exact_model_tracks_the_reference_to_1e9(law):
    """Reproduction: exact linearization, 10 cycles, error < 1e-9 rad."""
    case = PaperCase.from_file().without_friction()
    stop = case.cycles * case.period_s
    result = simulate(fed_loop(case, law), stop, options=PAPER_OPTIONS)
    t = np.linspace(0.0, stop, 40 * case.cycles * case.n_points + 1)
    q = result.sample("q", t)
    assert np.max(np.abs(q - result.sample("q_ref", t))) < 1e-9
    # and the generator's reference is the exact interpolating spline
    exact = np.asarray(periodic_bspline(case.exact_control_points, case.degree, case.knot_span_s)(t)).T
    assert np.max(np.abs(q - exact)) < 1e-8


def test_with_friction_the_pd_loop_does_not_track_exactly():
    """The same check fails when the model misses the plant's friction (the test can fail)."""
    case = PaperCase.from_file()
    stop = case.period_s
    result = simulate(fed_loop(case, "pd"), stop, options=PAPER_OPTIONS)
    t = np.linspace(0.0, stop, 361)
    assert np.max(np.abs(result.sample("q", t) - result.sample("q_ref", t))) > 1e-4


def test_a_plant_block_replaces_the_arm_and_gives_the_same_run():
    case = PaperCase.from_file()
    q0, qd0 = initial_arm_state(case, case.hold_sequence(case.exact_control_points))
    own = TwoLinkArm("my_arm", case.plant, q0, qd0)
    stop = case.period_s
    t = np.linspace(0.0, stop, 91)
    a = simulate(fed_loop(case, "pid"), stop, options=PAPER_OPTIONS).sample("q", t)
    b = simulate(fed_loop(case, "pid", plant=own), stop, options=PAPER_OPTIONS).sample("q", t)
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)


def test_a_plant_block_without_the_arm_ports_is_rejected():
    case = PaperCase.from_file()
    with pytest.raises(DiagramError, match=r"replacement plant(.|\n)*block: g(.|\n)*found: inputs \['u'\]"):
        rc_scheme(case, case.plant, plant=Gain("g", 1.0))
