"""The case file's runs: RC convergence at the via-points, RC against PID."""

import numpy as np
import pytest

from blockrc.errors import ParameterError
from blockrc.paper import PaperCase
from blockrc.paper.runs import build_scheme, run_case


@pytest.fixture(scope="module")
def case():
    return PaperCase.from_file()


def test_nominal_rc_via_point_error_vanishes_and_falls_every_cycle_from_cycle_6(case):
    run, _ = run_case(case, "rc", 0.0, 0)
    per_cycle = np.array(run.metrics.via_error_per_cycle)
    assert len(per_cycle) == case.cycles
    assert per_cycle[-1] < 1e-7 and run.metrics.via_error == per_cycle[-1]
    learning = per_cycle[case.rc_on_cycle:]  # cycles 6..10
    assert np.all(np.diff(learning) < 0), learning
    # before learning (cycles 1-4) the PD law alone leaves a constant error
    assert np.all(per_cycle[: case.rc_on_cycle - 1] > 1e-2)
    # between the via-points the error does not vanish (friction, FIR), but is small
    assert 1e-4 < run.metrics.max_error < 5e-3


@pytest.mark.parametrize("seed", range(5))
def test_gamma_half_rc_max_error_is_below_pid_for_every_seed(case, seed):
    rc, _ = run_case(case, "rc", 0.5, seed)
    pid, _ = run_case(case, "pid", 0.5, seed)
    assert rc.metrics.max_error < pid.metrics.max_error
    # the learning lowers the via-point error below the PID's
    assert rc.metrics.via_error < pid.metrics.via_error


def test_pid_via_point_error_does_not_vanish(case):
    """The integral scheme has no learning: its via-point error is the same every cycle."""
    run, _ = run_case(case, "pid", 0.0, 0)
    per_cycle = np.array(run.metrics.via_error_per_cycle)
    assert per_cycle[-1] > 1e-3
    np.testing.assert_allclose(per_cycle[1:], per_cycle[-1], rtol=1e-3)


def test_run_case_keeps_the_result_and_reports_the_knot_span(case):
    run, result = run_case(case.with_knot_span(0.25), "pid", 0.1, 2, keep_result=True)
    assert (run.scheme, run.gamma, run.seed, run.T) == ("pid", 0.1, 2, 0.25)
    assert result.time[-1] == pytest.approx(10 * 9 * 0.25)
    d = run.to_dict()
    assert list(d) == ["scheme", "gamma", "seed", "T", "max_error", "via_error", "via_error_per_cycle"]


def test_unknown_scheme_is_a_parameter_error(case):
    with pytest.raises(ParameterError, match=r"unknown scheme(.|\n)*found: 'ilc'"):
        build_scheme(case, "ilc", 0.0, 0)
