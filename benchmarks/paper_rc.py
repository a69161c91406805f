"""The case file's RC run, written out once for every implementation that is not blockrc.

This module restates ``shared/cases/paper-arm.md`` (nominal model, gamma = 0,
10 cycles of tau = N T = 4.5 s, PD law (16) inside the repetitive loop of Fig. 2,
Kp = 1, r = 4, learning from cycle 5) in plain equations, so that scipy, CasADi,
bdsim and PathSim compute the same thing as ``blockrc.paper.rc_scheme``.
The numbers come from the case file (through :class:`blockrc.paper.PaperCase`);
the equations below are ours.

Generator (ZOH + d = 3 moving averages, in closed form)
------------------------------------------------------
The control point ``p_k`` applied at the hit ``t_k = k T`` is held on
``[t_k, t_{k+1})``; three exact moving averages of that staircase give the
uniform cubic B-spline.  On span k, with ``s = (t - t_k) / T`` in [0, 1)::

    q*(t) = p_k b0(s) + p_{k-1} b1(s) + p_{k-2} b2(s) + p_{k-3} b3(s)
    b0 = s^3/6, b1 = (-3 s^3 + 3 s^2 + 3 s + 1)/6, b2 = (3 s^3 - 6 s^2 + 4)/6, b3 = (1 - s)^3/6

and ``qd*``, ``qdd*`` are its exact derivatives (``/T``, ``/T^2``).  Before the run
(``k < 0``) the generator is in its periodic steady state: ``p_k = hold[k mod N]``.

Discrete repetitive loop (at every hit k = 0 .. K)
-------------------------------------------------
::

    e_k = q*_k - q(t_k)                    (q*_k = via[:, k mod N])
    g_k = Kp e_k if k >= k_on else 0       (k_on = 4 N: first via-point of cycle 5)
    d_k = g_{k-3}                          (synchronising delay N - m - r = 3)
    c_k = d_k + c_{k-N}                    (internal model 1 / (1 - z^-N))
    u_k = via[:, (k + m + r) mod N] + c_k  (corrected via-points, m + r = 6 ahead)
    p_k = sum_{i=0}^{2r} h_i u_{k-i}       (FIR H(z), u_j = via[(j + 6) mod N] for j < 0)

Plant and controller (eq. 14-16)
--------------------------------
``tau = Mh(q) v + Ch(q, qd) qd + gh(q)`` with ``v = qdd* + KV (qd* - qd) + KP (q* - q)``
and the plant ``M(q) qdd + C(q, qd) qd + g(q) + D qd = tau``; at gamma = 0 the
controller's model is the plant without friction.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from blockrc.paper import PaperCase
from blockrc.paper.case import load_case
from blockrc.splines import fir_coefficients


@dataclass(frozen=True)
class RcRun:
    """Every number of the benchmark run, read from the case file.

    Attributes
    ----------
    via : ndarray, shape (2, N)
        Via-points ``q*_k`` [rad].
    hold : ndarray, shape (2, N)
        The generator's steady-state hold sequence (FIR control points, rolled by m).
    taps : ndarray, shape (2 r + 1,)
        FIR coefficients ``h_0 .. h_2r`` (causal order).
    T : float
        Knot span [s].
    spans : int
        Number of knot spans simulated (``cycles * N``); the run ends at ``spans * T``.
    k_on : int
        First hit whose error feeds the internal model.
    kp : float
        Learning gain.
    KP, KV : float
        PD gains of eq. (16).
    plant : tuple of float
        ``(J1, J2, m1, m2, lc1, lc2, l1, d1, d2, g0)`` of the true arm.
    model : tuple of float
        The same for the controller's model (friction set to zero).
    """

    via: np.ndarray
    hold: np.ndarray
    taps: np.ndarray
    T: float
    spans: int
    k_on: int
    kp: float
    KP: float
    KV: float
    plant: tuple[float, ...]
    model: tuple[float, ...]

    @property
    def N(self) -> int:
        return int(self.via.shape[1])

    @property
    def stop_time_s(self) -> float:
        return self.spans * self.T

    @property
    def advance(self) -> int:
        """``m + r``: the FIR is fed the via-points this many hits ahead."""
        return 2 + (self.taps.size - 1) // 2

    @property
    def correction_delay(self) -> int:
        """``N - m - r``: hits between measuring an error and storing it."""
        return self.N - self.advance

    def initial_window(self) -> np.ndarray:
        """``[p_{-1}, p_{-2}, p_{-3}]`` as rows (steady state before the run)."""
        return np.array([self.hold[:, (-j) % self.N] for j in (1, 2, 3)])

    def initial_state(self) -> np.ndarray:
        """``x(0) = (q*(0), qd*(0))``: the arm starts on the reference."""
        window = np.vstack([np.zeros(2), self.initial_window()])  # p_0 has weight 0 at s = 0
        q, qd, _ = spline_window(window, 0.0, self.T)
        return np.concatenate([q, qd])


def paper_rc_run() -> RcRun:
    """The RC run of the case file: nominal model, gamma = 0, 10 cycles."""
    case = PaperCase.from_file()
    gains = load_case()["controller"]["pd"]
    p = case.plant
    plant = (p.J[0], p.J[1], p.m[0], p.m[1], p.lc[0], p.lc[1], p.l[0], p.d[0], p.d[1], p.g0)
    model = plant[:7] + (0.0, 0.0, p.g0)
    return RcRun(
        via=np.array(case.via_points, dtype=float),
        hold=case.hold_sequence(case.fir_control_points),
        taps=np.asarray(fir_coefficients(case.degree, case.fir_r), dtype=float),
        T=float(case.knot_span_s),
        spans=int(case.cycles * case.n_points),
        k_on=int((case.rc_on_cycle - 1) * case.n_points),
        kp=float(case.kp),
        KP=float(gains["KP"]),
        KV=float(gains["KV"]),
        plant=tuple(float(v) for v in plant),
        model=tuple(float(v) for v in model),
    )


def spline_basis(s: Any) -> tuple[Any, Any, Any]:
    """Uniform cubic B-spline weights of ``p_k .. p_{k-3}`` and their s-derivatives.

    Returns three 4-tuples: values, first and second derivatives with respect to s.
    Works on floats and CasADi symbols.
    """
    s2, s3 = s * s, s * s * s
    values = (s3 / 6, (-3 * s3 + 3 * s2 + 3 * s + 1) / 6, (3 * s3 - 6 * s2 + 4) / 6, (1 - s) ** 3 / 6)
    first = (s2 / 2, (-9 * s2 + 6 * s + 3) / 6, (9 * s2 - 12 * s) / 6, -((1 - s) ** 2) / 2)
    second = (s, -3 * s + 1, 3 * s - 2, 1 - s)
    return values, first, second


def spline_window(window: Any, s: float, T: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``q*, qd*, qdd*`` on a span from its window ``[p_k, p_{k-1}, p_{k-2}, p_{k-3}]`` (rows)."""
    b0, b1, b2 = spline_basis(s)
    w = np.asarray(window)
    q = b0[0] * w[0] + b0[1] * w[1] + b0[2] * w[2] + b0[3] * w[3]
    qd = (b1[0] * w[0] + b1[1] * w[1] + b1[2] * w[2] + b1[3] * w[3]) / T
    qdd = (b2[0] * w[0] + b2[1] * w[1] + b2[2] * w[2] + b2[3] * w[3]) / (T * T)
    return q, qd, qdd


def arm_terms(q1: Any, q2: Any, qd1: Any, qd2: Any, par: tuple[float, ...], cos: Callable, sin: Callable) -> tuple:
    """``M11, M12, M22`` and ``n = C(q, qd) qd + g(q)`` of eq. (14) (no friction)."""
    J1, J2, m1, m2, lc1, lc2, l1, _, _, g0 = par
    c2, h = cos(q2), -m2 * l1 * lc2 * sin(q2)
    m11 = J1 + m1 * lc1 * lc1 + J2 + m2 * (l1 * l1 + lc2 * lc2 + 2 * l1 * lc2 * c2)
    m12 = J2 + m2 * (lc2 * lc2 + l1 * lc2 * c2)
    m22 = J2 + m2 * lc2 * lc2
    g12 = m2 * lc2 * g0 * cos(q1 + q2)
    n1 = h * qd2 * qd1 + h * (qd1 + qd2) * qd2 + (m1 * lc1 + m2 * l1) * g0 * cos(q1) + g12
    n2 = -h * qd1 * qd1 + g12
    return m11, m12, m22, n1, n2


def pd_torque(x: Any, ref: Any, run: RcRun, cos: Callable = math.cos, sin: Callable = math.sin) -> tuple[Any, Any]:
    """``tau = Mh(q) v + Ch qd + gh`` with the PD law (16).

    Parameters
    ----------
    x : sequence
        ``(q1, q2, qd1, qd2)``.
    ref : sequence
        ``(q1*, q2*, qd1*, qd2*, qdd1*, qdd2*)``.
    """
    q1, q2, qd1, qd2 = x[0], x[1], x[2], x[3]
    v1 = ref[4] + run.KV * (ref[2] - qd1) + run.KP * (ref[0] - q1)
    v2 = ref[5] + run.KV * (ref[3] - qd2) + run.KP * (ref[1] - q2)
    a11, a12, a22, an1, an2 = arm_terms(q1, q2, qd1, qd2, run.model, cos, sin)
    return a11 * v1 + a12 * v2 + an1, a12 * v1 + a22 * v2 + an2


def arm_acceleration(x: Any, tau: Any, run: RcRun, cos: Callable = math.cos, sin: Callable = math.sin) -> tuple[Any, Any]:
    """``qdd = M(q)^-1 (tau - C qd - g - D qd)`` of the true arm (friction included)."""
    q1, q2, qd1, qd2 = x[0], x[1], x[2], x[3]
    m11, m12, m22, n1, n2 = arm_terms(q1, q2, qd1, qd2, run.plant, cos, sin)
    r1 = tau[0] - n1 - run.plant[7] * qd1
    r2 = tau[1] - n2 - run.plant[8] * qd2
    det = m11 * m22 - m12 * m12
    return (m22 * r1 - m12 * r2) / det, (m11 * r2 - m12 * r1) / det


def closed_loop_acceleration(
    x: Any, ref: Any, run: RcRun, cos: Callable = math.cos, sin: Callable = math.sin
) -> tuple[Any, Any]:
    """``qdd`` of the arm under the PD inverse-dynamics law (controller, then arm)."""
    return arm_acceleration(x, pd_torque(x, ref, run, cos, sin), run, cos, sin)


def initial_loop_state(run: RcRun) -> np.ndarray:
    """The discrete loop's state before hit 0, one flat vector, oldest values first.

    Layout: ``g_{k-3} .. g_{k-1}`` (synchronising delay), ``c_{k-N} .. c_{k-1}``
    (internal model), ``u_{k-2r} .. u_{k-1}`` (FIR inputs), each a pair.
    """
    n_fir = run.taps.size - 1
    fir = [run.via[:, (j + run.advance) % run.N] for j in range(-n_fir, 0)]
    return np.concatenate([np.zeros(2 * run.correction_delay), np.zeros(2 * run.N), np.concatenate(fir)])


def loop_hit(run: RcRun, state: np.ndarray, k: int, q_k: Any) -> tuple[np.ndarray, np.ndarray]:
    """One hit of the discrete loop: ``(state_k, q(t_k)) -> (state_{k+1}, p_k)`` (pure)."""
    nd, nc = 2 * run.correction_delay, 2 * run.N
    g_hist, c_hist, u_hist = state[:nd], state[nd : nd + nc], state[nd + nc :]
    e = run.via[:, k % run.N] - np.asarray(q_k, dtype=float)
    g = run.kp * e if k >= run.k_on else np.zeros(2)
    c = g_hist[0:2] + c_hist[0:2]
    u = run.via[:, (k + run.advance) % run.N] + c
    inputs = np.concatenate([u_hist, u]).reshape(-1, 2)  # u_{k-2r} .. u_k
    p = np.zeros(2)
    for h_i, u_i in zip(run.taps[::-1], inputs):  # oldest first, like the FIR block
        p = p + h_i * u_i
    new_state = np.concatenate([g_hist[2:], g, c_hist[2:], c, u_hist[2:], u])
    return new_state, p


class RcLaw:
    """The discrete repetitive loop, hit by hit (see the module docstring).

    ``law.hit(k, q_k)`` takes the arm's angles at ``t_k`` and returns the control
    point ``p_k`` to hold on ``[t_k, t_{k+1})``.  One instance is one run.
    """

    def __init__(self, run: RcRun) -> None:
        self.run = run
        self.state = initial_loop_state(run)

    def hit(self, k: int, q_k: Any) -> np.ndarray:
        self.state, p = loop_hit(self.run, self.state, k, q_k)
        return p


def comparison_grid(run: RcRun, points_per_span: int = 8) -> np.ndarray:
    """The instants where every row reports q: ``points_per_span`` per span, and the stop time."""
    n = run.spans * points_per_span
    return np.arange(n + 1) * (run.T / points_per_span)
