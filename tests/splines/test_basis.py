"""Exact basis values, via-point lag and the FIR of eq. (3)-(4)."""

from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.interpolate import BSpline

from blockrc.errors import ParameterError
from blockrc.splines import (
    basis_value,
    fir_coefficients,
    knot_values,
    knot_values_exact,
    via_point_lag,
    via_point_weights,
    via_point_weights_exact,
)
from blockrc.splines.fir import _residue_coefficients

ALPHA = -2.0 + np.sqrt(3.0)


def test_cubic_knot_values_are_one_sixth_four_sixths_one_sixth():
    assert knot_values_exact(3) == (Fraction(1, 6), Fraction(2, 3), Fraction(1, 6))
    assert knot_values_exact(1) == (Fraction(1),)
    assert knot_values_exact(2) == (Fraction(1, 2), Fraction(1, 2))


@pytest.mark.parametrize("degree", range(1, 9))
def test_knot_values_match_scipy_basis_element(degree):
    element = BSpline.basis_element(np.arange(degree + 2), extrapolate=False)
    expected = element(np.arange(1, degree + 1))
    np.testing.assert_allclose(knot_values(degree), expected, rtol=0, atol=1e-15)
    assert sum(knot_values_exact(degree)) == 1


@pytest.mark.parametrize("degree", range(0, 7))
def test_basis_value_matches_scipy_at_rational_points(degree):
    element = BSpline.basis_element(np.arange(degree + 2), extrapolate=False)
    points = [Fraction(k, 7) for k in range(1, 7 * (degree + 1))]
    exact = np.array([float(basis_value(t, degree)) for t in points])
    np.testing.assert_allclose(exact, element(np.array([float(t) for t in points])), rtol=0, atol=1e-14)


def test_basis_value_is_zero_outside_the_support_and_box_for_degree_zero():
    assert basis_value(-1, 3) == 0 and basis_value(4, 3) == 0 and basis_value(Fraction(9, 2), 3) == 0
    assert basis_value(0, 0) == 1 and basis_value(Fraction(1, 2), 0) == 1 and basis_value(1, 0) == 0


@given(st.integers(1, 6), st.fractions(min_value=0, max_value=1, max_denominator=1000))
def test_partition_of_unity_holds_exactly(degree, t):
    assert sum(basis_value(t + k, degree) for k in range(degree + 1)) == 1


@pytest.mark.parametrize("degree", range(0, 8))
def test_via_point_lag_is_half_of_degree_plus_one(degree):
    lag = via_point_lag(degree)
    assert lag == Fraction(degree + 1, 2)
    assert (lag.denominator == 1) == (degree % 2 == 1)


def test_via_point_weights_are_knot_values_for_odd_and_half_knots_for_even_degree():
    for degree in (1, 3, 5, 7):
        assert via_point_weights_exact(degree) == knot_values_exact(degree)
    assert via_point_weights_exact(2) == (Fraction(1, 8), Fraction(3, 4), Fraction(1, 8))
    assert via_point_weights_exact(4) == tuple(basis_value(Fraction(k, 2), 4) for k in (1, 3, 5, 7, 9))
    np.testing.assert_array_equal(via_point_weights(2), [0.125, 0.75, 0.125])


def test_cubic_fir_is_equation_4_exactly():
    r = 6
    expected = np.array([(1 - ALPHA) / (1 + ALPHA) * ALPHA ** abs(i) for i in range(-r, r + 1)])
    np.testing.assert_array_equal(fir_coefficients(3, r), expected)
    assert fir_coefficients(3, 0)[0] == pytest.approx(np.sqrt(3.0), abs=1e-15)


def test_degree_one_fir_is_the_identity_padded_with_zeros():
    np.testing.assert_array_equal(fir_coefficients(1, 3), [0, 0, 0, 1, 0, 0, 0])
    np.testing.assert_array_equal(fir_coefficients(1, 0), [1])


def test_quadratic_fir_root_is_minus_three_plus_two_sqrt_two():
    a = -3.0 + 2.0 * np.sqrt(2.0)
    h = fir_coefficients(2, 4)
    np.testing.assert_allclose(h, (1 - a) / (1 + a) * a ** np.abs(np.arange(-4, 5)), rtol=1e-15)


def test_residue_method_agrees_with_equation_4():
    weights = np.array([1.0, 4.0, 1.0]) / 6.0
    np.testing.assert_allclose(_residue_coefficients(weights, 8), fir_coefficients(3, 8), rtol=1e-13)


@pytest.mark.parametrize("degree", range(1, 9))
def test_long_fir_inverts_the_via_point_weights(degree):
    r = 60
    product = np.convolve(via_point_weights(degree), fir_coefficients(degree, r))
    centre = len(product) // 2
    impulse = np.zeros_like(product)
    impulse[centre] = 1.0
    core = slice(centre - r // 2, centre + r // 2 + 1)
    np.testing.assert_allclose(product[core], impulse[core], rtol=0, atol=1e-12)


@pytest.mark.parametrize("degree", range(1, 9))
def test_fir_is_symmetric_and_sums_to_one(degree):
    h = fir_coefficients(degree, 80)
    np.testing.assert_allclose(h, h[::-1], rtol=0, atol=1e-15)
    assert h.sum() == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: knot_values(0), "degree is too small"),
        (lambda: knot_values(2.0), "degree must be an integer"),
        (lambda: fir_coefficients(True, 2), "degree must be an integer"),
        (lambda: fir_coefficients(3, -1), "r is too small"),
        (lambda: fir_coefficients(3, 1.5), "r must be an integer"),
        (lambda: basis_value(0.5, 3), "t must be rational"),
        (lambda: via_point_lag(-1), "degree is too small"),
    ],
)
def test_invalid_arguments_raise_parameter_error(call, match):
    with pytest.raises(ParameterError, match=match):
        call()
