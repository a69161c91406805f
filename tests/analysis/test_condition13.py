"""Condition (13): exact maxima against an independent evaluation, certification, Kp range."""

from fractions import Fraction
from math import comb, factorial, sqrt

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from blockrc.analysis import LoopFunction, check_condition_13, kp_range
from blockrc.analysis import trig_polynomial
from blockrc.errors import ParameterError

T = 0.5


def cardinal_bspline(t: Fraction, d: int) -> Fraction:
    """B^d(t) by the truncated-power formula (independent of blockrc.splines)."""
    return sum(((-1) ** k * comb(d + 1, k) * (t - k) ** d for k in range(d + 2) if t - k > 0), Fraction(0)) / factorial(d)


def eq4_taps(r: int) -> np.ndarray:
    """h(i) of the paper's eq. (4), d = 3."""
    a = -2 + sqrt(3)
    return np.array([(1 - a) / (1 + a) * a ** abs(i) for i in range(-r, r + 1)])


def direct_loop(theta: np.ndarray, r, kp: float = 1.0) -> np.ndarray:
    """L(e^{j theta}) = Kp H z^m P by complex exponentials of the knot-value polynomial."""
    z = np.exp(1j * np.asarray(theta, dtype=float))
    m = 2
    plant = sum(float(cardinal_bspline(Fraction(j), 3)) * z ** (-j) for j in range(1, 4))
    if r is None:
        w = z**m * plant
        h = 1.0 / w
    else:
        h = sum(c * z ** (-i) for i, c in zip(range(-r, r + 1), eq4_taps(r)))
    return kp * h * z**m * plant


def independent_max_abs(r, kp: float = 1.0) -> float:
    """Dense grid, then bounded scalar refinement around the best grid points."""
    theta = np.linspace(0, np.pi, 20001)
    f = np.abs(direct_loop(theta, r, kp) - 1)
    best = float(f.max())
    for i in np.argsort(f)[-6:]:
        lo, hi = theta[max(i - 1, 0)], theta[min(i + 1, theta.size - 1)]
        res = minimize_scalar(lambda t: -abs(direct_loop(np.array([t]), r, kp)[0] - 1), bounds=(lo, hi),
                              method="bounded", options={"xatol": 1e-13})
        best = max(best, -float(res.fun))
    return best


@pytest.mark.parametrize("r", list(range(1, 9)) + [None])
def test_max_abs_L_minus_1_agrees_with_direct_evaluation(r):
    loop = LoopFunction.exact(3, 1.0, T) if r is None else LoopFunction.truncated(3, r, 1.0, T)
    result = check_condition_13(loop)
    assert result.max_abs_L_minus_1 == pytest.approx(independent_max_abs(r), abs=1e-10)
    assert result.satisfied and result.certified


@pytest.mark.parametrize("degree, r, kp", [(3, 1, 1.0), (3, 4, 1.0), (3, 4, 2.5), (5, 2, 0.7), (7, 3, 1.0), (3, 6, 1.3)])
def test_certified_maximum_and_dense_grid_agree(degree, r, kp):
    loop = LoopFunction.truncated(degree, r, kp, T)
    result = check_condition_13(loop)
    theta = np.linspace(0, np.pi, 1_000_001)
    grid = np.max(np.abs(loop.evaluate(theta / T) - 1))
    assert grid <= result.max_abs_L_minus_1 + 1e-14
    assert result.max_abs_L_minus_1 - grid < 1e-9
    assert result.max_abs_L_minus_1 <= result.bernstein_bound
    assert abs(result.grid_max - grid) < 1e-6  # python-control on its own grid
    assert abs(np.abs(loop.evaluate(np.array([result.omega_at_max])) - 1)[0] - result.max_abs_L_minus_1) < 1e-14


def test_python_control_response_equals_the_cosine_polynomial():
    for loop in (LoopFunction.truncated(3, 4, 1.0, T), LoopFunction.exact(3, 1.0, T), LoopFunction.cyclic(3, 9, 1.0, T)):
        omega = np.linspace(-np.pi / T, np.pi / T, 301)
        assert np.max(np.abs(loop.python_control_response(omega) - loop.evaluate(omega))) < 1e-12


def test_kp_range_for_r4_is_close_to_zero_two_and_exact_at_its_ends():
    loop = LoopFunction.truncated(3, 4, 1.0, T)
    gains = kp_range(loop)
    theta = np.linspace(0, np.pi, 200001)
    lam = direct_loop(theta, 4).real
    assert gains.low == 0.0
    assert gains.high == pytest.approx(2.0 / lam.max(), rel=1e-9)
    assert 1.99 < gains.high < 2.0
    assert check_condition_13(loop.with_kp(gains.high * (1 - 1e-7))).satisfied
    assert not check_condition_13(loop.with_kp(gains.high * (1 + 1e-7))).satisfied
    assert not check_condition_13(loop.with_kp(-0.1)).satisfied
    assert gains.contains(1.0) and not gains.contains(2.5)


def test_gain_outside_the_range_is_reported_as_violating_13_and_certified():
    result = check_condition_13(LoopFunction.truncated(3, 4, 2.5, T))
    assert not result.satisfied and result.certified
    assert result.max_abs_L_minus_1 == pytest.approx(independent_max_abs(4, 2.5), abs=1e-10)
    assert result.margin < 0


def test_extrema_of_a_known_cosine_polynomial():
    a = np.array([0.25, 0.0, 0.0, 1.0])  # 0.25 + cos(3 theta)
    ext = trig_polynomial.extrema(a)
    assert ext.max_value == pytest.approx(1.25, abs=1e-14) and ext.min_value == pytest.approx(-0.75, abs=1e-14)
    # cos(3 theta) = -1 at pi/3 and pi, = 1 at 0 and 2 pi/3: all must be candidates
    for theta in (0.0, np.pi / 3, 2 * np.pi / 3, np.pi):
        assert np.min(np.abs(ext.critical_thetas - theta)) < 1e-9
    assert 1.25 <= trig_polynomial.bernstein_bound(a) < 1.25 * 1.01


def test_bernstein_grid_must_be_fine_enough():
    with pytest.raises(ParameterError, match="too coarse"):
        trig_polynomial.bernstein_bound(np.ones(50), points=10)


def test_even_degree_is_refused_with_a_reason():
    with pytest.raises(ParameterError, match="odd spline degree"):
        LoopFunction.truncated(2, 4)
