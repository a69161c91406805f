"""The repetitive-control builder (paper Fig. 2-3): delays, causality, convergence."""

import numpy as np
import pytest

from blockrc import DiagramBuilder, simulate
from blockrc.blocks import DiscreteTransferFunction
from blockrc.errors import DiagramError, ParameterError
from blockrc.paper import PaperCase
from blockrc.paper.runs import run_case
from blockrc.splines import knot_values
from blockrc.systems.repetitive_control import rc_timing, repetitive_control


def test_timing_of_the_paper_case():
    t = rc_timing(9, 3, 4)
    assert (t.n_points, t.lag, t.r, t.advance, t.correction_delay) == (9, 2, 4, 6, 3)
    assert rc_timing(9, 3, 4, correction_shift=1).correction_delay == 4
    assert rc_timing(9, 5, 2).lag == 3


def test_too_few_via_points_make_the_loop_non_causal():
    with pytest.raises(DiagramError, match=r"not causal(.|\n)*expected: N >= 6(.|\n)*found: N = 5"):
        rc_timing(5, 3, 4)
    with pytest.raises(DiagramError, match="not causal"):
        rc_timing(6, 3, 4, correction_shift=-1)


def test_even_degrees_are_rejected():
    with pytest.raises(ParameterError, match="odd spline degree"):
        rc_timing(9, 2, 4)


def discretised_generator(case):
    """P(z) = Z{H0 M^3}: the generator seen at the knots (exact linearization, eq. 12)."""
    b = DiagramBuilder("P")
    p = b.add(DiscreteTransferFunction("P_z", np.r_[0.0, knot_values(case.degree)], [1.0],
                                       period_s=case.knot_span_s, width=2))
    b.export_input(p.input("u"), "p")
    b.export_output(p.output("y"), "q")
    return b.build()


def via_errors_per_cycle(case, r, enable_cycle=2):
    rc = repetitive_control("rc", discretised_generator(case), case.via_points, case.knot_span_s, case.degree, r,
                            enable_at_s=(enable_cycle - 1) * case.period_s)
    result = simulate(rc, case.cycles * case.period_s)
    t_k = np.arange(case.cycles * case.n_points) * case.knot_span_s
    e = result.sample("e", t_k + case.knot_span_s / 2)  # the held error of each via-point
    return np.abs(e).reshape(case.cycles, case.n_points, 2).max(axis=(1, 2))


def test_exact_inverse_fir_reproduces_the_via_points_on_the_discretised_generator():
    """r=None: H(z) z^m P(z) = 1 exactly, so the via-points are hit from cycle 2 on (after P's rest start)."""
    errors = via_errors_per_cycle(PaperCase.from_file(), None)
    assert errors[0] > 0.1  # P(z) starts at rest
    assert np.all(errors[1:] < 1e-13)


def test_truncated_fir_error_is_learnt_away_on_the_discretised_generator():
    errors = via_errors_per_cycle(PaperCase.from_file(), 4)
    assert 1e-3 < errors[1] < 1e-2  # the FIR truncation error (r = 4), before learning
    assert errors[-1] < 1e-12
    assert np.all(np.diff(errors[1:]) <= 1e-15)


@pytest.mark.parametrize("shift", [1, -1])
def test_shifting_the_correction_by_one_via_point_diverges(shift):
    """Reproduction: the delays are right, not tuned -- one via-point off and the loop grows."""
    case = PaperCase.from_file()
    aligned, _ = run_case(case, "rc", 0.0, 0)
    shifted, _ = run_case(case, "rc", 0.0, 0, correction_shift=shift)
    per_cycle = np.array(shifted.metrics.via_error_per_cycle)
    on = case.rc_on_cycle - 1  # index of the first learning cycle
    np.testing.assert_allclose(per_cycle[: on - 1], aligned.metrics.via_error_per_cycle[: on - 1], rtol=1e-6)
    growth = per_cycle[on + 1:]
    assert np.all(np.diff(growth) > 0), per_cycle  # grows every cycle once learning acts
    assert per_cycle[-1] > 5 * per_cycle[on - 1]  # and is many times the error before learning
    assert per_cycle[-1] > 1e5 * aligned.metrics.via_error
