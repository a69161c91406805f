"""Finding and locating zero crossings of witness functions (rules E1, E2).

The guard values of every witness element are checked at the recorded nodes of
each integration interval against the element's last known sign. An element
*crosses* when it was negative and is now zero or positive (a rising crossing)
or was positive and is now zero or negative (falling), in a direction its
witness watches. The first node where some element crosses brackets the
crossing; :func:`locate` then narrows the bracket with the Illinois variant of
regula falsi, integrating the state from the bracket's left node to each trial
time, until it is shorter than the event tolerance. The event instant is the
bracket's right end, where the crossing has happened.
"""

from __future__ import annotations

from typing import Callable, Optional

import numpy as np


def crossed(g: np.ndarray, signs: np.ndarray, rising: np.ndarray, falling: np.ndarray) -> np.ndarray:
    """Elements of ``g`` that crossed zero relative to their last signs ``signs``."""
    return (rising & (signs < 0) & (g >= 0)) | (falling & (signs > 0) & (g <= 0))


def advance_signs(signs: np.ndarray, g: np.ndarray) -> np.ndarray:
    """The last nonzero signs after seeing the values ``g``."""
    out = signs.copy()
    nz = g != 0
    out[nz] = np.sign(g[nz])
    return out


def settle_signs(signs: np.ndarray, g: np.ndarray, rate: np.ndarray) -> np.ndarray:
    """Signs just after an event instant: the sign of ``g``; where ``g`` is zero,
    the sign of its rate (the side it moves to); else unchanged."""
    out = advance_signs(signs, g)
    zero = (g == 0) & (rate != 0)
    out[zero] = np.sign(rate[zero])
    return out


def first_crossing(
    g: np.ndarray, signs: np.ndarray, rising: np.ndarray, falling: np.ndarray
) -> tuple[Optional[int], np.ndarray]:
    """The first row of ``g`` (nodes x elements) where some element crosses.

    Returns ``(index, signs)``: the node index (None if nothing crosses) and the
    last signs *before* that node (after all nodes if nothing crosses).
    """
    s = signs
    for j in range(g.shape[0]):
        if crossed(g[j], s, rising, falling).any():
            return j, s
        s = advance_signs(s, g[j])
    return None, s


def polynomial_guess(
    times: np.ndarray, g: np.ndarray, j: int, elements: np.ndarray
) -> Optional[float]:
    """The earliest root in ``(times[j-1], times[j]]`` of the Chebyshev interpolants
    of the guard ``elements`` through all nodes of the interval (a first guess)."""
    a, b = float(times[0]), float(times[-1])
    if not b > a:
        return None
    lo, hi = float(times[j - 1]), float(times[j])
    best: Optional[float] = None
    for i in np.flatnonzero(elements):
        coefs = np.polynomial.chebyshev.chebfit(2 * (times - a) / (b - a) - 1, g[:, i], len(times) - 1)
        roots = np.polynomial.chebyshev.chebroots(coefs)
        real = roots[np.abs(roots.imag) < 1e-9].real
        ts = a + (real + 1) * (b - a) / 2
        ts = ts[(ts > lo) & (ts <= hi)]
        if ts.size:
            t = float(ts.min())
            best = t if best is None else min(best, t)
    return best


#: Regula falsi steps allowed to narrow a crossing's bracket.
LOCATE_ITERATIONS = 100


def locate(
    guard_at: Callable[[float], np.ndarray],
    lo: float, g_lo: np.ndarray, hi: float, g_hi: np.ndarray,
    signs: np.ndarray, rising: np.ndarray, falling: np.ndarray, tol: float, max_iterations: int = LOCATE_ITERATIONS,
    guess: Optional[float] = None,
) -> tuple[float, np.ndarray]:
    """Narrow the bracket ``[lo, hi]`` of the earliest crossing to ``tol``.

    ``guard_at(t)`` gives the guard values at ``t``. No element crosses at ``lo``
    (relative to ``signs``), some element does at ``hi``. A ``guess`` (e.g. from
    :func:`polynomial_guess`) is tried first, then a point a few tolerances
    beyond it, so a good guess closes the bracket in two evaluations. Returns the
    bracket's right end and the guard values there.
    """
    f_lo = g_lo.astype(float).copy()
    f_hi = g_hi.astype(float).copy()
    side = 0
    trials = [] if guess is None else [guess]
    follow_up = True  # one point just past the guess, then regula falsi
    for _ in range(max_iterations):
        width = hi - lo
        if width <= tol:
            break
        if trials:
            t_m = trials.pop(0)
            if not lo < t_m < hi:
                continue
            g_m = guard_at(t_m)
            if crossed(g_m, signs, rising, falling).any():
                hi, g_hi, f_hi = t_m, g_m, g_m.astype(float).copy()
                nxt = t_m - 0.5 * tol
            else:
                lo, f_lo = t_m, g_m.astype(float).copy()
                nxt = t_m + 0.5 * tol
            if follow_up and lo < nxt < hi:
                trials.append(nxt)
            follow_up = False
            continue
        active = crossed(g_hi, signs, rising, falling)
        estimates = []
        for i in np.flatnonzero(active):
            denom = f_hi[i] - f_lo[i]
            estimates.append(lo - f_lo[i] * width / denom if denom != 0 else lo + 0.5 * width)
        t_m = min(estimates) if estimates else lo + 0.5 * width
        # keep the trial strictly inside, at least a small fraction from either end
        margin = min(0.25 * width, max(0.5 * tol, 1e-3 * width))
        t_m = min(max(t_m, lo + margin), hi - margin)
        g_m = guard_at(t_m)
        if crossed(g_m, signs, rising, falling).any():
            hi, g_hi, f_hi = t_m, g_m, g_m.astype(float).copy()
            if side == -1:  # the left end was kept twice: halve its weight (Illinois)
                f_lo *= 0.5
            side = -1
        else:
            lo, f_lo = t_m, g_m.astype(float).copy()
            if side == 1:
                f_hi *= 0.5
            side = 1
    return hi, g_hi


__all__ = ["crossed", "advance_signs", "settle_signs", "first_crossing", "locate", "polynomial_guess"]
