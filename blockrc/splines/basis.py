"""The uniform B-spline basis function, evaluated exactly.

The uniform basis of degree ``d`` with unit knot span is the ``d``-fold
convolution of the unit box with itself, with support ``[0, d + 1]``:

.. math::

    B^d(t) = \\frac{1}{d!} \\sum_{k=0}^{d+1} (-1)^k \\binom{d+1}{k} (t - k)_+^d .

This is the impulse response of the paper's generator (Sec. 2.1): a zero-order
hold of one span followed by ``d`` moving-average filters
``M(s) = (1 - e^{-sT}) / (T s)``, with time measured in spans. All values here
are computed with :class:`fractions.Fraction`, so they are exact.
"""

from __future__ import annotations

from fractions import Fraction
from math import comb, factorial
from typing import Union

import numpy as np

from ..errors import ParameterError
from ..framework.checks import check_int

RationalLike = Union[int, Fraction]


def basis_value(t: RationalLike, degree: int) -> Fraction:
    """Exact value of the uniform B-spline basis ``B^d(t)``.

    Parameters
    ----------
    t : int or Fraction
        Abscissa in knot spans (the support is ``[0, degree + 1]``).
    degree : int
        Spline degree ``d >= 0``. Degree 0 is the box of the zero-order hold,
        1 on ``[0, 1)`` and 0 elsewhere.

    Returns
    -------
    Fraction
        ``B^d(t)``, exact.
    """
    degree = check_int(degree, None, "degree", 0)
    if isinstance(t, bool) or not isinstance(t, (int, Fraction)):
        raise ParameterError(
            "t must be rational for an exact value",
            parameter="t",
            expected="int or fractions.Fraction",
            found=repr(t),
        )
    t = Fraction(t)
    if t < 0 or t >= degree + 1:
        return Fraction(0)
    total = Fraction(0)
    for k in range(degree + 2):
        shifted = t - k
        if shifted < 0:
            break
        power = shifted**degree if degree > 0 else Fraction(1)
        total += (-1) ** k * comb(degree + 1, k) * power
    return total / factorial(degree)


def knot_values_exact(degree: int) -> tuple[Fraction, ...]:
    """Exact values of ``B^d`` at its interior knots ``1, ..., d``.

    Parameters
    ----------
    degree : int
        Spline degree ``d >= 1``.

    Returns
    -------
    tuple of Fraction
        ``(B^d(1), ..., B^d(d))``, e.g. ``(1/6, 2/3, 1/6)`` for ``d = 3``.
    """
    degree = check_int(degree, None, "degree", 1)
    return tuple(basis_value(j, degree) for j in range(1, degree + 1))


def knot_values(degree: int) -> np.ndarray:
    """Values of ``B^d`` at its interior knots ``1, ..., d``.

    Parameters
    ----------
    degree : int
        Spline degree ``d >= 1``.

    Returns
    -------
    numpy.ndarray
        Shape ``(d,)``, the exact rationals of :func:`knot_values_exact`
        rounded once to float64; they sum to 1 (partition of unity).

    Examples
    --------
    >>> knot_values(3) * 6
    array([1., 4., 1.])
    """
    return np.array([float(v) for v in knot_values_exact(degree)])


def via_point_lag(degree: int) -> Fraction:
    """Delay, in spans, from a control point to its via-point.

    A control point applied at ``k T`` (held by the zero-order hold for one
    span, then fed through ``d`` filters ``M(s)``) produces the basis
    ``B^d(t / T - k)``, whose peak, the via-point it defines, is reached at
    ``(k + m) T`` with ``m = (d + 1) / 2`` (paper Sec. 3, Fig. 2).

    Parameters
    ----------
    degree : int
        Spline degree ``d >= 0``.

    Returns
    -------
    Fraction
        ``m = (d + 1) / 2`` spans. For odd ``d`` it is an integer and the
        via-points sit on knots. For even ``d`` it is a half-integer: the
        via-points sit at half-knots, midway between the instants at which
        the hold switches, so a discrete loop with period ``T`` sampling the
        via-points is offset by ``T / 2`` from the hold's switching instants.
    """
    degree = check_int(degree, None, "degree", 0)
    return Fraction(degree + 1, 2)


def via_point_weights_exact(degree: int) -> tuple[Fraction, ...]:
    """Exact weights linking control points to a via-point.

    With the via-point of control point ``p_k`` at the peak of its basis,
    ``q_j = sum_i w_i p_(j - i)`` where ``w_i = B^d(m + i)``,
    ``i = -c, ..., c`` and ``m`` is :func:`via_point_lag`.

    Parameters
    ----------
    degree : int
        Spline degree ``d >= 1``.

    Returns
    -------
    tuple of Fraction
        The symmetric weights ``(w_-c, ..., w_c)``: for odd ``d`` the knot
        values (``c = (d - 1) / 2``), for even ``d`` the values at the
        half-knots ``1/2, 3/2, ..., d + 1/2`` (``c = d / 2``), e.g.
        ``(1/8, 3/4, 1/8)`` for ``d = 2``.
    """
    degree = check_int(degree, None, "degree", 1)
    lag = via_point_lag(degree)
    half_width = degree // 2
    return tuple(basis_value(lag + i, degree) for i in range(-half_width, half_width + 1))


def via_point_weights(degree: int) -> np.ndarray:
    """Interpolation weights ``w_i = B^d(m + i)`` as floats.

    Parameters
    ----------
    degree : int
        Spline degree ``d >= 1``.

    Returns
    -------
    numpy.ndarray
        Shape ``(2 c + 1,)``; see :func:`via_point_weights_exact`.
    """
    return np.array([float(v) for v in via_point_weights_exact(degree)])
