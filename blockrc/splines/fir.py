"""The FIR H(z) that maps via-points to control points (eq. 3-4).

Interpolation links the two sequences through the symmetric Laurent
polynomial of the via-point weights ``w_i = B^d(m + i)``
(:func:`~blockrc.splines.basis.via_point_weights`):

.. math::

    Q(z) = B(z) P(z), \\qquad B(z) = \\sum_{i=-c}^{c} w_i z^{-i}.

``H(z) = 1 / B(z)`` expanded as the two-sided series that converges on the
unit circle is the exact (non-causal, infinite) inverse; eq. (3) truncates it
to ``|i| <= r``. The coefficients are computed as follows.

* ``c = 0`` (``d = 1``): ``B(z) = 1`` and ``H`` is the identity.
* ``c = 1`` (``d = 2, 3``): ``z B(z) = w_1 (z - a)(z - 1/a)`` with the root
  ``a = -s/2 + sqrt(s^2/4 - 1)``, ``s = w_0 / w_1`` (exact rational), inside
  the unit circle, and ``h(i) = (1 - a) / (1 + a) a^|i|`` because
  ``B(1) = 1``. For ``d = 3`` (``s = 4``) this is eq. (4) with
  ``a = -2 + sqrt(3)`` to the last bit; for ``d = 2`` (``s = 6``)
  ``a = -3 + 2 sqrt(2)``.
* ``c >= 2``: partial fractions. ``P(z) = z^c B(z)`` is palindromic (an
  Euler-Frobenius polynomial) with ``c`` simple real negative roots ``rho_j``
  inside the unit circle and their reciprocals outside. The residue theorem
  on the unit circle gives
  ``h(i) = sum_j rho_j^(|i| + c - 1) / P'(rho_j)``, the roots being found by
  :func:`numpy.roots` and polished by Newton steps.

The coefficients decay like ``|rho_max|^|i|`` (``|a| = 0.268`` for ``d = 3``),
so the truncation error of eq. (3) is of order ``|rho_max|^(r + 1)``.
"""

from __future__ import annotations

import math

import numpy as np

from ..framework.checks import check_int, check_points
from .basis import via_point_weights_exact


def _quadratic_coefficients(s_half: float, r: int) -> np.ndarray:
    """h(-r..r) for ``c = 1`` from the root of ``z^2 + s z + 1``."""
    a = -s_half + math.sqrt(s_half * s_half - 1.0)
    gain = (1.0 - a) / (1.0 + a)
    return np.array([gain * a ** abs(i) for i in range(-r, r + 1)])


def _residue_coefficients(weights: np.ndarray, r: int) -> np.ndarray:
    """h(-r..r) by the residues at the roots inside the unit circle."""
    half_width = (len(weights) - 1) // 2
    roots = np.roots(weights)
    inside = roots[np.abs(roots) < 1.0]
    derivative = np.polyder(weights)
    for _ in range(3):
        inside = inside - np.polyval(weights, inside) / np.polyval(derivative, inside)
    slopes = np.polyval(derivative, inside)
    powers = np.abs(np.arange(-r, r + 1)) + half_width - 1
    terms = inside[np.newaxis, :] ** powers[:, np.newaxis] / slopes[np.newaxis, :]
    return np.real(terms.sum(axis=1))


def fir_coefficients(degree: int, r: int) -> np.ndarray:
    """Coefficients ``h(-r), ..., h(r)`` of the FIR H(z) of eq. (3).

    Parameters
    ----------
    degree : int
        Spline degree ``d >= 1``.
    r : int
        Truncation ``r >= 0``: taps ``|i| <= r``; the online filter then
        needs ``r`` spans of delay (paper Sec. 2.1, Fig. 2).

    Returns
    -------
    numpy.ndarray
        Shape ``(2 r + 1,)``; entry ``r + i`` is ``h(i)``, symmetric. For
        ``d = 3``, ``h(i) = (1 - a) / (1 + a) a^|i|``, ``a = -2 + sqrt(3)``
        (eq. 4). The method for the other degrees is in the module docstring;
        for even ``d`` the weights inverted are the half-knot values (the
        via-points sit at half-knots, see
        :func:`~blockrc.splines.basis.via_point_lag`).

    Examples
    --------
    >>> fir_coefficients(1, 2)
    array([0., 0., 1., 0., 0.])
    """
    degree = check_int(degree, None, "degree", 1)
    r = check_int(r, None, "r", 0)
    weights = via_point_weights_exact(degree)
    half_width = len(weights) // 2
    if half_width == 0:
        coefficients = np.zeros(2 * r + 1)
        coefficients[r] = 1.0 / float(weights[0])
        return coefficients
    if half_width == 1:
        return _quadratic_coefficients(float(weights[1] / weights[0] / 2), r)
    return _residue_coefficients(np.array([float(w) for w in weights]), r)


def fir_control_points(via_points: np.ndarray, degree: int, r: int) -> np.ndarray:
    """Control points from cyclic via-points by the truncated FIR.

    This is the periodic steady state of the online filter of eq. (3),
    ``p_k = sum_(|i| <= r) h(i) q_(k - i)``, indices modulo ``N``, without its
    ``r``-span delay. As ``r -> infinity`` it tends to
    :func:`~blockrc.splines.interpolation.cyclic_control_points`.

    Parameters
    ----------
    via_points : array_like
        Shape ``(m, N)`` (``m`` channels, ``N`` cyclic points) or ``(N,)``.
    degree : int
        Spline degree ``d >= 1``.
    r : int
        Truncation ``r >= 0``.

    Returns
    -------
    numpy.ndarray
        Control points, same shape as ``via_points``; ``p_k`` is aligned with
        ``q_k`` as in :func:`~blockrc.splines.interpolation.cyclic_control_points`.
    """
    points = check_points(via_points, None, "via_points")
    coefficients = fir_coefficients(degree, r)
    result = np.zeros_like(points)
    for i, h in zip(range(-r, r + 1), coefficients):
        result += h * np.roll(points, i, axis=-1)
    return result
