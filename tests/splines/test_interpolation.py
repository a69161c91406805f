"""Exact cyclic interpolation, truncated FIR, periodic spline."""

import numpy as np
import pytest
from scipy.interpolate import BSpline, make_interp_spline

from blockrc.errors import ParameterError
from blockrc.paper.case import load_case
from blockrc.splines import (
    cyclic_control_points,
    fir_coefficients,
    fir_control_points,
    periodic_bspline,
    via_point_lag,
)

CASE = load_case()["reference"]
VIA = np.array(CASE["via_points"])
SPAN_S = CASE["T"]
ALPHA = -2.0 + np.sqrt(3.0)


def independent_spline(control_points, degree, span_s, lag, t):
    """sum_k p_(k mod N) B^d(t/T - k + lag) from scipy basis elements."""
    n_points = control_points.shape[-1]
    element = BSpline.basis_element(np.arange(degree + 2), extrapolate=False)
    u = np.asarray(t) / span_s + lag
    total = np.zeros(control_points.shape[:-1] + u.shape)
    for k in range(int(np.floor(u.min())) - degree - 2, int(np.ceil(u.max())) + 2):
        values = np.nan_to_num(element(u - k))
        total += np.multiply.outer(control_points[..., k % n_points], values)
    return total


def test_cubic_solve_satisfies_the_case_file_system():
    p = cyclic_control_points(VIA, 3)
    lhs = (np.roll(p, 1, axis=1) + 4 * p + np.roll(p, -1, axis=1)) / 6
    np.testing.assert_allclose(lhs, VIA, rtol=0, atol=1e-14)


@pytest.mark.parametrize("degree", range(1, 8))
def test_exact_solve_passes_through_every_via_point(degree):
    p = cyclic_control_points(VIA, degree)
    times = np.arange(VIA.shape[1]) * SPAN_S
    values = independent_spline(p, degree, SPAN_S, float(via_point_lag(degree)), times)
    np.testing.assert_allclose(values, VIA, rtol=0, atol=1e-12)
    np.testing.assert_allclose(periodic_bspline(p, degree, SPAN_S)(times), VIA, rtol=0, atol=1e-12)


@pytest.mark.parametrize("degree", [1, 3, 5])
def test_periodic_spline_and_derivatives_match_scipy_periodic_interpolant(degree):
    times = np.arange(VIA.shape[1] + 1) * SPAN_S
    closed = np.concatenate([VIA, VIA[:, :1]], axis=1)
    reference = make_interp_spline(times, closed, k=degree, bc_type="periodic", axis=1)
    spline = periodic_bspline(cyclic_control_points(VIA, degree), degree, SPAN_S)
    t = np.linspace(0.0, times[-1], 397, endpoint=False) + 0.0017  # off the knots: order d jumps there
    for order in range(degree + 1):
        scale = SPAN_S**-order
        np.testing.assert_allclose(spline(t, order), reference(t, order), rtol=0, atol=1e-11 * scale * 10**order)


@pytest.mark.parametrize("degree", [0, 2, 3, 4])
def test_periodic_spline_matches_independent_sum_at_any_phase(degree):
    rng = np.random.default_rng(1)
    p = rng.normal(size=(2, 7))
    t = np.linspace(-4.0, 9.0, 211) + 0.0013  # off the knots (degree 0 jumps)
    for lag in (0, via_point_lag(degree), 0.3):
        spline = periodic_bspline(p, degree, 0.4, lag)
        np.testing.assert_allclose(spline(t), independent_spline(p, degree, 0.4, float(lag), t), atol=1e-13)


@pytest.mark.parametrize("degree", [1, 2, 3, 4])
def test_periodic_spline_repeats_every_n_spans_with_its_derivatives(degree):
    spline = periodic_bspline(cyclic_control_points(VIA, degree), degree, SPAN_S)
    t = np.linspace(0.1, 4.4, 50)
    period_s = VIA.shape[1] * SPAN_S
    for order in range(degree):
        np.testing.assert_allclose(spline(t + 3 * period_s, order), spline(t, order), atol=1e-10)


@pytest.mark.parametrize("degree", range(1, 6))
def test_each_moving_average_raises_the_degree_by_one(degree):
    """q_d(t) = (1/T) integral_(t-T)^t q_(d-1), the chain M(s)^d."""
    p = cyclic_control_points(VIA, 3)
    spline = periodic_bspline(p, degree, SPAN_S, lag_spans=0)
    t = np.linspace(-1.0, 6.0, 9)
    for joint in range(2):
        previous = periodic_bspline(p[joint], degree - 1, SPAN_S, lag_spans=0)
        averaged = [previous.integrate(s - SPAN_S, s) / SPAN_S for s in t]
        np.testing.assert_allclose(spline(t)[joint], averaged, atol=1e-13)


@pytest.mark.parametrize("degree", range(1, 7))
def test_control_point_applied_at_kt_is_reached_m_spans_later(degree):
    p = cyclic_control_points(VIA, degree)
    generator = periodic_bspline(p, degree, SPAN_S, lag_spans=0)
    times = (np.arange(VIA.shape[1]) + float(via_point_lag(degree))) * SPAN_S
    np.testing.assert_allclose(generator(times), VIA, atol=1e-12)


def test_one_dimensional_via_points_keep_their_shape():
    p = cyclic_control_points(VIA[0], 3)
    assert p.shape == (9,)
    np.testing.assert_allclose(p, cyclic_control_points(VIA, 3)[0], atol=1e-15)
    assert fir_control_points(VIA[0], 3, 4).shape == (9,)
    assert periodic_bspline(p, 3, SPAN_S)(np.array([0.0, 0.5])).shape == (2,)


def test_short_cycles_wrap_the_weights():
    via = np.array([[0.2, -0.7]])
    for degree in (3, 5, 6):
        p = cyclic_control_points(via, degree)
        times = np.arange(2) * 0.3
        np.testing.assert_allclose(periodic_bspline(p, degree, 0.3)(times), via, atol=1e-12)


def test_fir_error_decays_like_alpha_to_the_r_on_an_impulse():
    impulse = np.zeros(64)
    impulse[0] = 1.0
    exact = cyclic_control_points(impulse, 3)
    errors = np.array([np.max(np.abs(fir_control_points(impulse, 3, r) - exact)) for r in range(1, 12)])
    np.testing.assert_allclose(errors[1:] / errors[:-1], abs(ALPHA), rtol=1e-6)
    np.testing.assert_allclose(errors, np.abs(fir_coefficients(3, 12)[12 + 2 :][: len(errors)]), rtol=1e-6)


def test_fir_error_on_the_case_is_bounded_by_the_tail_and_vanishes():
    exact = cyclic_control_points(VIA, 3)
    h0 = fir_coefficients(3, 0)[0]
    errors = []
    for r in range(0, 14):
        error = np.max(np.abs(fir_control_points(VIA, 3, r) - exact))
        tail = 2 * h0 * abs(ALPHA) ** (r + 1) / (1 - abs(ALPHA)) * np.max(np.abs(VIA))
        assert error <= tail
        errors.append(error)
    slope = np.polyfit(np.arange(14), np.log(errors), 1)[0]
    assert slope == pytest.approx(np.log(abs(ALPHA)), abs=0.1)
    assert np.max(np.abs(fir_control_points(VIA, 3, 40) - exact)) < 1e-13


def test_case_fir_with_r_4_is_close_to_the_exact_control_points():
    error = np.max(np.abs(fir_control_points(VIA, 3, CASE["fir_r"]) - cyclic_control_points(VIA, 3)))
    assert 1e-4 < error < 1e-2


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: cyclic_control_points([[0.0, np.nan]], 3), "via_points must be finite"),
        (lambda: cyclic_control_points(np.zeros((1, 2, 3)), 3), "wrong shape"),
        (lambda: cyclic_control_points(np.zeros((2, 0)), 3), "wrong shape"),
        (lambda: cyclic_control_points(VIA, 0), "degree is too small"),
        (lambda: fir_control_points(VIA, 3, -2), "r is too small"),
        (lambda: periodic_bspline(VIA, 3, 0.0), "knot_span_s must be positive"),
        (lambda: periodic_bspline(VIA, 3, "x"), "knot_span_s must be a number"),
    ],
)
def test_invalid_inputs_raise_parameter_error(call, match):
    with pytest.raises(ParameterError, match=match):
        call()
