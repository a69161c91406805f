"""Certified extrema of real cosine polynomials on ``[0, pi]``.

A real, even trigonometric polynomial of degree ``n``,

.. math::

    f(\\theta) = \\sum_{k=0}^{n} a_k \\cos(k \\theta),

is a polynomial in ``x = cos(theta)`` with the *same* coefficients in the
Chebyshev basis, ``f = sum_k a_k T_k(x)``, because ``T_k(cos theta) =
cos(k theta)``. Two methods bound it on the whole interval, not at samples:

* **Critical points** (:func:`extrema`): ``df/dtheta = -sin(theta) p'(x)``, so
  the extrema on ``[0, pi]`` are at ``theta = 0, pi`` and at the real roots of
  ``p'(x)`` in ``[-1, 1]``. The roots are the eigenvalues of the Chebyshev
  companion matrix (:func:`numpy.polynomial.chebyshev.chebroots`); every
  eigenvalue within ``1e-6`` of the real segment is kept and polished by
  Newton steps on ``p'``. The maximum is then the largest ``|f|`` over this
  finite candidate set: exact up to floating-point root accuracy.
* **Bernstein bound** (:func:`bernstein_bound`): Bernstein's inequality
  ``max |f'| <= n max |f|`` and a grid of spacing ``h`` in ``theta`` give
  ``max |f| <= G / (1 - n h / 2)`` with ``G`` the grid maximum plus a bound of
  the rounding error of each evaluation. This is a rigorous upper bound that
  does not depend on any root finder.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.polynomial import chebyshev

from ..errors import ParameterError

#: Imaginary part below which a companion eigenvalue counts as a real root.
REAL_ROOT_TOLERANCE = 1e-6


@dataclass(frozen=True)
class Extrema:
    """Maximum and minimum of a cosine polynomial on ``[0, pi]``.

    Attributes
    ----------
    max_value, theta_at_max : float
        ``max f`` and where it is reached [rad].
    min_value, theta_at_min : float
        ``min f`` and where it is reached [rad].
    critical_thetas : ndarray
        Every candidate examined (the endpoints and the critical points) [rad].
    """

    max_value: float
    theta_at_max: float
    min_value: float
    theta_at_min: float
    critical_thetas: np.ndarray

    @property
    def max_abs(self) -> float:
        """``max |f|``."""
        return max(abs(self.max_value), abs(self.min_value))

    @property
    def theta_at_max_abs(self) -> float:
        """Where ``|f|`` is largest [rad]."""
        return self.theta_at_max if abs(self.max_value) >= abs(self.min_value) else self.theta_at_min


def _coefficients(a: np.ndarray) -> np.ndarray:
    arr = np.asarray(a, dtype=float).reshape(-1)
    if arr.size == 0 or not np.all(np.isfinite(arr)):
        raise ParameterError(
            "cosine coefficients must be a non-empty finite vector", parameter="a", found=repr(arr)[:80]
        )
    return arr


def evaluate(a: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """``f(theta) = sum_k a_k cos(k theta)``, by Clenshaw in ``x = cos theta``."""
    return chebyshev.chebval(np.cos(np.asarray(theta, dtype=float)), _coefficients(a))


def critical_points(a: np.ndarray) -> np.ndarray:
    """``x = cos theta`` of the interior critical points of ``f`` in ``(-1, 1)``."""
    a = _coefficients(a)
    if a.size <= 1:
        return np.zeros(0)
    d1 = chebyshev.chebder(a)
    if not np.any(d1):
        return np.zeros(0)
    d2 = chebyshev.chebder(d1)
    roots = chebyshev.chebroots(np.trim_zeros(d1, "b")) if np.trim_zeros(d1, "b").size > 1 else np.zeros(0)
    roots = roots[np.abs(np.imag(roots)) < REAL_ROOT_TOLERANCE].real
    roots = roots[(roots > -1.0 - 1e-9) & (roots < 1.0 + 1e-9)]
    for _ in range(4):  # Newton on p'(x)
        slope = chebyshev.chebval(roots, d2)
        step = np.where(slope != 0, chebyshev.chebval(roots, d1) / np.where(slope != 0, slope, 1.0), 0.0)
        roots = roots - step
    return np.clip(roots, -1.0, 1.0)


def extrema(a: np.ndarray) -> Extrema:
    """Exact extrema of ``f`` on ``[0, pi]`` from its critical points.

    Parameters
    ----------
    a : array_like
        Cosine coefficients ``a_0, ..., a_n``.

    Returns
    -------
    Extrema
    """
    a = _coefficients(a)
    xs = np.concatenate([[1.0, -1.0], critical_points(a)])
    thetas = np.arccos(xs)
    values = chebyshev.chebval(xs, a)
    i_max, i_min = int(np.argmax(values)), int(np.argmin(values))
    order = np.argsort(thetas)
    return Extrema(float(values[i_max]), float(thetas[i_max]), float(values[i_min]), float(thetas[i_min]), thetas[order])


def bernstein_bound(a: np.ndarray, points: int = 4097) -> float:
    """Rigorous upper bound of ``max |f|`` on ``[0, pi]`` from a uniform grid.

    With ``points`` equally spaced ``theta`` (spacing ``h = pi / (points - 1)``),
    every ``theta`` is within ``h / 2`` of a grid point, and Bernstein's
    inequality ``|f'| <= n max|f|`` gives ``max|f| <= G + (h/2) n max|f|``, i.e.
    ``max|f| <= G / (1 - n h / 2)``. ``G`` is the grid maximum of ``|f|`` plus
    ``4 (n + 2) eps sum_k |a_k|``, a bound of the rounding error of Clenshaw's
    recurrence in double precision.

    Parameters
    ----------
    a : array_like
        Cosine coefficients ``a_0, ..., a_n``.
    points : int
        Grid points; the grid must be fine enough that ``n h < 2``.

    Returns
    -------
    float
        An upper bound of ``max_{theta in [0, pi]} |f(theta)|``.
    """
    a = _coefficients(a)
    n = a.size - 1
    h = np.pi / (points - 1)
    if n * h / 2 >= 1.0:
        raise ParameterError(
            "grid too coarse for the Bernstein bound", parameter="points", expected=f"> {int(n * np.pi / 2) + 1}",
            found=points,
        )
    grid = np.abs(evaluate(a, np.linspace(0.0, np.pi, points)))
    rounding = 4.0 * (n + 2) * np.finfo(float).eps * float(np.sum(np.abs(a)))
    return float((grid.max() + rounding) / (1.0 - n * h / 2.0))
