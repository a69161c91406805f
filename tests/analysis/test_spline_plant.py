"""Z{H0 M^d}: knot values, python-control form, and the simulated blocks."""

import numpy as np
import pytest

from blockrc.analysis import spline_plant
from blockrc.errors import ParameterError


@pytest.mark.parametrize("degree", [1, 2, 3, 5])
def test_simulated_pulse_response_of_zoh_and_moving_averages_is_the_knot_values(degree):
    exact = spline_plant.pulse_response(degree)
    simulated = spline_plant.sampled_pulse_response(degree, 0.5)
    assert np.max(np.abs(simulated - exact)) < 1e-9


def test_cubic_pulse_response_is_one_four_one_over_six():
    assert np.allclose(spline_plant.pulse_response(3), np.array([0, 1, 4, 1, 0]) / 6, atol=1e-16)


def test_transfer_function_has_the_knot_values_as_impulse_response():
    import control

    sys = spline_plant.transfer_function(3, 0.25)
    assert sys.dt == 0.25
    pulse = np.array([1.0, 0, 0, 0, 0, 0])  # Kronecker pulse (impulse_response scales by 1/dt)
    y = control.forced_response(sys, T=np.arange(6) * 0.25, U=pulse).outputs
    assert np.allclose(np.ravel(y), [0, 1 / 6, 4 / 6, 1 / 6, 0, 0], atol=1e-14)


def test_bad_degree_names_the_parameter():
    with pytest.raises(ParameterError, match="degree"):
        spline_plant.pulse_response(0)
