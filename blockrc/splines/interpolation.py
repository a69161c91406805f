"""Exact cyclic B-spline interpolation and the periodic spline.

Index and time conventions (the case file, ``paper-arm.md``)
-----------------------------------------------------------
The reference is the periodic spline (eq. 1 extended cyclically)

.. math::

    q(t) = \\sum_{k \\in \\mathbb{Z}} p_{k \\bmod N} \\, B^d(t / T - k + m),
    \\qquad m = (d + 1) / 2,

so that the basis of control point ``p_k`` peaks at ``t = k T`` and the
interpolation condition (2) reads ``q(k T) = q*_k``. For ``d = 3`` that is
``(p_(k-1) + 4 p_k + p_(k+1)) / 6 = q*_k``: control point ``p_k`` is aligned
with via-point ``q*_k``. In the generator, ``p_k`` is the value the
zero-order hold holds during ``[(k - m) T, (k - m + 1) T)``; equivalently,
the hold's input during ``[j T, (j + 1) T)`` is ``p_((j + m) mod N)``, so a
control point applied at ``j T`` is reached as a via-point at ``(j + m) T``.
For even ``d`` the hold switches at half-integer multiples of ``T`` on this
time axis (the via-points sit at half-knots).
"""

from __future__ import annotations

from fractions import Fraction
from typing import Union

import numpy as np
from scipy.interpolate import BSpline
from scipy.linalg import LinAlgError, solve_circulant

from ..errors import ParameterError
from ..framework.checks import check_int, check_points, check_real
from .basis import via_point_lag, via_point_weights

LagLike = Union[int, float, Fraction]


def circulant_column(degree: int, n_points: int) -> np.ndarray:
    """First column of the circulant map from control to via-points.

    Parameters
    ----------
    degree : int
        Spline degree ``d >= 1``.
    n_points : int
        Number ``N >= 1`` of cyclic points.

    Returns
    -------
    numpy.ndarray
        Shape ``(N,)``: ``q = C p`` with ``C[k, j] = column[(k - j) mod N]``;
        the weights ``w_i`` wrap around (and add up) when ``N < 2 c + 1``.
    """
    n_points = check_int(n_points, None, "n_points", 1)
    weights = via_point_weights(degree)
    half_width = len(weights) // 2
    column = np.zeros(n_points)
    for i, w in zip(range(-half_width, half_width + 1), weights):
        column[i % n_points] += w
    return column


def cyclic_control_points(via_points: np.ndarray, degree: int) -> np.ndarray:
    """Control points of the periodic spline through via-points.

    Solves the circulant system of eq. (2) for a closed curve, e.g.
    ``(p_(k-1) + 4 p_k + p_(k+1)) / 6 = q*_k`` for ``d = 3``, indices modulo
    ``N``. This is the ``r -> infinity`` limit of the FIR of eq. (3).

    Parameters
    ----------
    via_points : array_like
        Shape ``(m, N)`` (``m`` joints, ``N`` cyclic via-points) or ``(N,)``.
    degree : int
        Spline degree ``d >= 1``.

    Returns
    -------
    numpy.ndarray
        Control points, same shape; ``p_k`` is aligned with ``q*_k`` (its
        basis peaks at ``t = k T``, see the module docstring).
    """
    points = check_points(via_points, None, "via_points")
    degree = check_int(degree, None, "degree", 1)
    column = circulant_column(degree, points.shape[-1])
    try:
        solution = solve_circulant(column, points, baxis=-1, outaxis=-1)
    except LinAlgError as exc:
        raise ParameterError(
            "the cyclic interpolation system is singular",
            parameter="via_points",
            found=f"{points.shape[-1]} points, degree {degree}",
        ) from exc
    return np.real(solution)


def periodic_bspline(
    control_points: np.ndarray,
    degree: int,
    knot_span_s: float,
    lag_spans: LagLike | None = None,
) -> BSpline:
    """The periodic spline of control points, as a scipy BSpline.

    Builds ``q(t) = sum_k p_(k mod N) B^d(t / T - k + lag)`` with periodic
    extrapolation (period ``N T``). Its derivatives up to order ``d`` are
    ``spline(t, nu)`` or ``spline.derivative(nu)``.

    Parameters
    ----------
    control_points : array_like
        Shape ``(m, N)`` or ``(N,)``.
    degree : int
        Spline degree ``d >= 0`` (0 gives the hold's staircase).
    knot_span_s : float
        Knot span ``T`` [s].
    lag_spans : int, float or Fraction, optional
        Phase in spans. The default, :func:`via_point_lag` ``(d + 1) / 2``, is
        the case file's phasing, ``q(k T) = q*_k`` when the control points come
        from :func:`cyclic_control_points`. ``0`` is the raw generator: the
        hold holds ``p_k`` during ``[k T, (k + 1) T)``.

    Returns
    -------
    scipy.interpolate.BSpline
        ``spline(t)`` has shape ``(m,) + t.shape`` for 2-D control points,
        ``t.shape`` for 1-D ones.
    """
    points = check_points(control_points, None, "control_points")
    degree = check_int(degree, None, "degree", 0)
    span_s = check_real(knot_span_s, None, "knot_span_s", positive=True)
    lag = via_point_lag(degree) if lag_spans is None else Fraction(lag_spans)
    whole = lag.numerator // lag.denominator
    fraction = float(lag - whole)
    n_points = points.shape[-1]
    knots = (np.arange(n_points + 2 * degree + 1) - degree - fraction) * span_s
    indices = (np.arange(n_points + degree) - degree + whole) % n_points
    coefficients = points[..., indices]
    return BSpline(knots, coefficients, degree, extrapolate="periodic", axis=points.ndim - 1)
