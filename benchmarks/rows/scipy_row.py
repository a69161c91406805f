"""Hand-written scipy ``solve_ivp``: one right-hand side, one solve per knot span.

The discrete loop runs in Python between spans (the events are the hits
``t_k = k T``, known in advance); inside a span the reference is the span's
cubic polynomial, so the right-hand side is smooth and the solver never steps
over a jump.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from ..paper_rc import RcLaw, RcRun, closed_loop_acceleration, spline_basis
from . import Prepared

NAME = "scipy solve_ivp"


def solve(run: RcRun, grid: np.ndarray, method: str = "DOP853", rtol: float = 1e-8, atol: float = 1e-10) -> np.ndarray:
    """Simulate the run and return ``q`` on ``grid`` (a multiple of the spans, as from ``comparison_grid``)."""
    per_span = (grid.size - 1) // run.spans
    T = run.T
    law = RcLaw(run)
    window = list(run.initial_window())  # p_{k-1}, p_{k-2}, p_{k-3} before hit k
    x = run.initial_state()
    out = np.empty((grid.size, 2))

    def rhs(t: float, x: np.ndarray, t_k: float, w0, w1, w2, w3) -> list[float]:
        s = (t - t_k) / T
        b0, b1, b2 = spline_basis(s)
        ref = (
            b0[0] * w0[0] + b0[1] * w1[0] + b0[2] * w2[0] + b0[3] * w3[0],
            b0[0] * w0[1] + b0[1] * w1[1] + b0[2] * w2[1] + b0[3] * w3[1],
            (b1[0] * w0[0] + b1[1] * w1[0] + b1[2] * w2[0] + b1[3] * w3[0]) / T,
            (b1[0] * w0[1] + b1[1] * w1[1] + b1[2] * w2[1] + b1[3] * w3[1]) / T,
            (b2[0] * w0[0] + b2[1] * w1[0] + b2[2] * w2[0] + b2[3] * w3[0]) / (T * T),
            (b2[0] * w0[1] + b2[1] * w1[1] + b2[2] * w2[1] + b2[3] * w3[1]) / (T * T),
        )
        a1, a2 = closed_loop_acceleration(x, ref, run, math.cos, math.sin)
        return [x[2], x[3], a1, a2]

    for k in range(run.spans):
        t_k, t_next = k * T, (k + 1) * T
        p = law.hit(k, x[:2])
        window = [p] + window[:3]
        w = tuple(tuple(float(v) for v in row) for row in window)
        t_eval = grid[k * per_span : (k + 1) * per_span + 1]
        sol = solve_ivp(rhs, (t_k, t_next), x, method=method, rtol=rtol, atol=atol, t_eval=t_eval, args=(t_k, *w))
        if sol.status != 0:
            raise RuntimeError(f"solve_ivp failed on span {k}: {sol.message}")
        out[k * per_span : (k + 1) * per_span] = sol.y[:2, :-1].T
        x = sol.y[:, -1]
    out[-1] = x[:2]
    return out


def prepare(run: RcRun, grid: np.ndarray, method: str = "DOP853", rtol: float = 1e-8, atol: float = 1e-10) -> Prepared:
    """The scipy row: DOP853 at rtol 1e-8 (atol 1e-10), the run from the case."""
    return Prepared(lambda: solve(run, grid, method, rtol, atol),
                    [f"{method}, rtol={rtol:g}, atol={atol:g}, one solve_ivp per knot span"])
