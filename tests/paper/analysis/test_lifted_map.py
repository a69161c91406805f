"""The real loop's lifted map: orbit, spectral radius, and prediction against simulation."""

import numpy as np
import pytest

from blockrc.paper.analysis.convergence import compare_rates, geometric_rate
from blockrc.paper.analysis.lifted_map import lifted_map


@pytest.fixture(scope="module")
def comparisons(case):
    return [compare_rates(case, 0.5, seed) for seed in range(5)]


def test_predicted_and_simulated_rates_agree_within_ten_percent(comparisons):
    for c in comparisons:
        assert c.relative_difference < 0.10, c
        assert 0 < c.simulated_rate < 1 and c.spectral_radius < 1


def test_rates_are_geometric_means_of_the_simulated_errors(comparisons):
    for c in comparisons:
        v = np.asarray(c.simulated_errors)
        assert c.simulated_rate == pytest.approx(np.prod(v[6:10] / v[5:9]) ** 0.25, rel=1e-12)
        assert geometric_rate(v, 6, 10) == c.simulated_rate
        assert len(c.predicted_errors) == 5 and c.predicted_errors[0] == pytest.approx(v[5], rel=0.02)


def test_converged_orbit_has_zero_via_errors_and_is_periodic(comparisons):
    lm = comparisons[1].lifted
    assert np.max(np.abs(lm.orbit.via_errors)) < 1e-10
    assert np.max(np.abs(lm.orbit.states[-1] - lm.orbit.states[0])) < 1e-10
    assert lm.monodromy.shape == (4 + 2 * 3 + 2 * 9 + 2 * 3,) * 2
    assert lm.error_map.shape == (18, 18)
    assert lm.norm2 >= lm.error_map_spectral_radius - 1e-12


def test_nominal_model_converges_much_faster_than_the_uncertain_one(case, comparisons):
    nominal = lifted_map(case, case.plant.with_uncertainty(0.0, 0))
    uncertain = comparisons[0].lifted
    # nominal controller (only the plant's friction differs): L ~ 1, rate ~ FIR truncation
    assert nominal.spectral_radius < 0.05 < uncertain.spectral_radius


def test_frictionless_nominal_arm_has_the_rate_of_the_discrete_fig3_loop(case):
    """Two independent routes: CasADi sensitivities of the nonlinear arm loop, and the
    generic linearisation of the library's discrete Fig. 3 loop (P(z) = Z{H0 M^d})."""
    from blockrc.paper.analysis.nominal_loop import discrete_nominal_cycle_rate

    arm = case.plant.without_friction()
    lifted = lifted_map(case, arm, plant=arm)
    for kp in (1.0, 1.5):
        expected = discrete_nominal_cycle_rate(case, kp)
        assert lifted_map(case, arm, plant=arm, kp=kp).spectral_radius == pytest.approx(expected, rel=1e-6)
    assert lifted.spectral_radius < 0.05
