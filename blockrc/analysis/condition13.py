"""Condition (13): ``|L(e^{j omega T}) - 1| < 1`` on ``[0, pi / T]``, certified.

``L`` is real on the unit circle (:mod:`.loop_function`), so
``|L - 1|^2 - 1 = L (L - 2)`` and condition (13) is ``0 < L < 2`` on the
whole interval. :func:`check_condition_13` computes

* ``max |L - 1|`` exactly from the critical points of the cosine polynomial
  ``L - 1`` (:func:`.trig_polynomial.extrema`), with the frequency where it
  occurs and the margin ``1 - max |L - 1|``;
* a rigorous upper bound from a grid and Bernstein's inequality
  (:func:`.trig_polynomial.bernstein_bound`), independent of the root finder;
* python-control's frequency response on a dense grid as a cross-check.

The result is *certified* when the two bounds agree (the exact maximum lies
below the Bernstein bound, which is within its stated slack of the maximum)
and the Bernstein bound, not only the sampled maximum, is below 1 -- then the
inequality holds at every frequency of the interval, not only at samples.

Because ``L = K_p Lambda`` with ``Lambda = H W`` independent of ``K_p``,
(13) holds for exactly the gains ``0 < K_p < 2 / max Lambda`` provided
``min Lambda > 0`` (:func:`kp_range`).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any, Optional

import numpy as np

from . import trig_polynomial
from .loop_function import LoopFunction

#: Grid points of the Bernstein bound and of the python-control cross-check.
GRID_POINTS = 20001

METHOD = (
    "exact critical points of the cosine polynomial L-1 (Chebyshev companion roots + Newton), "
    "certified by a rigorous grid bound with Bernstein's inequality max|f'| <= n max|f|"
)


@dataclass(frozen=True)
class Condition13:
    """The outcome of condition (13) for one loop function.

    Attributes
    ----------
    degree, r, kp, T : int, int or None, float, float
        The loop (``r = None``: exact inverse).
    label : str
        ``"r=4"``, ``"exact"``, ...
    max_abs_L_minus_1 : float
        ``max_{omega in [0, pi/T]} |L(e^{j omega T}) - 1|`` (exact critical points).
    omega_at_max : float
        Where it occurs [rad/s].
    margin : float
        ``1 - max_abs_L_minus_1``; positive when (13) holds.
    satisfied : bool
        ``max_abs_L_minus_1 < 1``.
    certified : bool
        The Bernstein bound confirms the maximum on the whole interval
        (``max <= bound <= max + slack`` of its construction) and proves the
        verdict: if (13) holds, the rigorous bound itself is below 1; if it is
        violated, ``omega_at_max`` is a witness frequency.
    bernstein_bound : float
        Rigorous upper bound of ``max |L - 1|``.
    grid_max : float
        Maximum on the python-control frequency grid (``GRID_POINTS`` points).
    method : str
        How the maximum was obtained and certified.
    """

    degree: int
    r: Optional[int]
    kp: float
    T: float
    label: str
    max_abs_L_minus_1: float
    omega_at_max: float
    margin: float
    satisfied: bool
    certified: bool
    bernstein_bound: float
    grid_max: float
    method: str

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (the fields of ``blockrc analyze --json``)."""
        return asdict(self)


def check_condition_13(loop: LoopFunction, grid_points: int = GRID_POINTS) -> Condition13:
    """Check condition (13) for ``loop`` on ``omega in [0, pi / T]``.

    Parameters
    ----------
    loop : LoopFunction
        The loop function.
    grid_points : int
        Points of the Bernstein grid and of the python-control grid.

    Returns
    -------
    Condition13
    """
    a = loop.cosine_coefficients(shift=1.0)
    ext = trig_polynomial.extrema(a)
    max_abs = ext.max_abs
    n = a.size - 1
    h = np.pi / (grid_points - 1)
    bound = trig_polynomial.bernstein_bound(a, grid_points)
    # the bound exceeds the true maximum by at most max * (n h / 2) / (1 - n h / 2) + rounding
    slack = max_abs * (n * h / 2) / (1 - n * h / 2) + 1e-12 * max(1.0, max_abs)
    consistent = bool(max_abs <= bound + 1e-13 and bound - max_abs <= slack + 1e-13)
    # satisfied: proven by the rigorous bound; violated: the critical point is a witness
    certified = consistent and (bound < 1.0 if max_abs < 1.0 else True)
    omega = np.linspace(0.0, np.pi / loop.knot_span_s, grid_points)
    grid_max = float(np.max(np.abs(loop.python_control_response(omega) - 1.0)))
    return Condition13(
        degree=loop.degree, r=loop.r, kp=loop.kp, T=loop.knot_span_s, label=loop.label,
        max_abs_L_minus_1=float(max_abs), omega_at_max=float(ext.theta_at_max_abs / loop.knot_span_s),
        margin=float(1.0 - max_abs), satisfied=bool(max_abs < 1.0), certified=certified,
        bernstein_bound=bound, grid_max=grid_max, method=METHOD,
    )


@dataclass(frozen=True)
class KpRange:
    """The gains ``K_p`` for which (13) holds: the open interval ``(low, high)``.

    Attributes
    ----------
    low, high : float
        Bounds (``low = 0``); ``high = 2 / max Lambda``. Both ``nan`` if no gain works.
    lambda_min, lambda_max : float
        Extrema of ``Lambda = H W`` on the unit circle (exact critical points).
    omega_at_lambda_max : float
        Where ``Lambda`` is largest [rad/s] (the frequency that limits ``K_p``).
    """

    low: float
    high: float
    lambda_min: float
    lambda_max: float
    omega_at_lambda_max: float

    @property
    def empty(self) -> bool:
        return bool(np.isnan(self.high))

    def contains(self, kp: float) -> bool:
        """Whether (13) holds for ``kp``."""
        return (not self.empty) and self.low < kp < self.high


def kp_range(loop: LoopFunction) -> KpRange:
    """The range of ``K_p`` satisfying (13), for the degree and FIR of ``loop``.

    ``|K_p Lambda - 1| < 1`` for all ``theta`` iff ``0 < K_p Lambda(theta) < 2``
    for all ``theta``: if ``Lambda > 0`` on the circle this is
    ``0 < K_p < 2 / max Lambda``, otherwise no gain satisfies (13).

    Parameters
    ----------
    loop : LoopFunction
        Only its degree, FIR and ``T`` matter (``K_p`` is ignored).

    Returns
    -------
    KpRange
    """
    unit = loop.with_kp(1.0)
    ext = trig_polynomial.extrema(unit.cosine_coefficients())
    T = loop.knot_span_s
    if ext.min_value <= 0.0:
        return KpRange(float("nan"), float("nan"), ext.min_value, ext.max_value, ext.theta_at_max / T)
    return KpRange(0.0, 2.0 / ext.max_value, ext.min_value, ext.max_value, ext.theta_at_max / T)
