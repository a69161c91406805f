"""A gain outside the Kp range of (13) makes the nominal loop diverge in simulation."""

import numpy as np
import pytest

from blockrc.analysis import LoopFunction, check_condition_13, kp_range
from blockrc.paper.analysis.nominal_loop import nominal_via_errors
from blockrc.paper.runs import run_case


def test_fig3_loop_diverges_outside_the_range_and_converges_inside(case):
    loop = LoopFunction.truncated(case.degree, case.fir_r, 1.0, case.knot_span_s)
    gains = kp_range(loop)
    bad_kp = 2.5
    assert not gains.contains(bad_kp) and not check_condition_13(loop.with_kp(bad_kp)).satisfied
    errors = nominal_via_errors(case, bad_kp, 8)
    ratios = errors[1:] / errors[:-1]
    assert np.all(ratios > 1.3) and errors[-1] > 10 * errors[0]
    # the worst harmonic (omega = 0) grows by |1 - Kp Lambda(0)| per cycle
    growth = abs(1 - bad_kp * loop.evaluate(np.array([0.0]))[0])
    assert ratios[-1] == pytest.approx(growth, rel=0.05)
    good = nominal_via_errors(case, 1.0, 5)
    assert good[-1] < 1e-6 * good[0] * 1e3


def test_nominal_arm_loop_diverges_with_a_gain_outside_the_range(case):
    run, _ = run_case(case.with_(cycles=8), "rc", 0.0, 0, kp=2.5)
    v = np.asarray(run.metrics.via_error_per_cycle)
    learning = v[case.rc_on_cycle - 1 :]
    assert np.all(np.diff(learning) > 0) and learning[-1] > 3 * learning[0]


def test_linearised_discrete_fig3_loop_is_unstable_exactly_outside_the_range(case):
    from blockrc.paper.analysis.nominal_loop import discrete_nominal_cycle_rate

    assert discrete_nominal_cycle_rate(case, 2.5) > 1.3
    assert discrete_nominal_cycle_rate(case, 1.0) < 0.05


def test_condition_13_is_sufficient_for_the_discrete_fig3_loop(case):
    from blockrc.paper.analysis.nominal_loop import discrete_nominal_cycle_rate

    high = kp_range(LoopFunction.truncated(case.degree, case.fir_r, 1.0, case.knot_span_s)).high
    for kp in (0.2, high * (1 - 1e-4)):
        assert discrete_nominal_cycle_rate(case, kp) < 1.0
