"""One knot span of the paper's arm loop (Fig. 4) as a CasADi integrator.

On the span ``[k T, (k + 1) T]`` the generator's outputs are fixed
polynomials in the local time ``sigma = (t - k T) / T`` whose coefficients
are linear in the ``d + 1`` control points that are active on the span:

.. math::

    q^\\star(kT + \\sigma T) = \\sum_{l=0}^{d} p_{k-l} \\, B^d(l + \\sigma),
    \\qquad \\dot q^\\star = \\frac{1}{T} \\sum_l p_{k-l} B^{d\\prime}(l + \\sigma),
    \\quad \\ddot q^\\star = \\frac{1}{T^2} \\sum_l p_{k-l} B^{d\\prime\\prime}(l + \\sigma),

(``p_j`` is the control point held on ``[j T, (j + 1) T)``, the output of the
generator's periodic steady state, :func:`blockrc.systems.steady_state_signal`).
The arm (with friction) under the inverse-dynamics PD law (15)-(16) with the
controller's (uncertain, frictionless) model then evolves by an autonomous ODE
in ``x = (q, qd)``, the same on every span. The span map

.. math::

    x_{k+1} = F(x_k, [p_k, p_{k-1}, \\dots, p_{k-d}])

is a CVODES integrator (``casadi.integrator``); its Jacobians come from the
integrator's forward sensitivities (``casadi.jacobian``), not from finite
differences.
"""

from __future__ import annotations

from fractions import Fraction
from math import comb, factorial
from typing import Any, Optional

import casadi as ca
import numpy as np

from ...robots import ArmParameters, forward_dynamics, inverse_dynamics_torque, pd_law
from ...robots.inverse_dynamics import PD_KP, PD_KV

#: CVODES tolerances of the span integrator.
SPAN_RTOL = 1e-11
SPAN_ATOL = 1e-13


def basis_piece_coefficients(degree: int) -> np.ndarray:
    """Polynomial pieces of ``B^d``: ``B^d(l + sigma) = sum_i C[l, i] sigma^i``.

    Returns
    -------
    numpy.ndarray
        Shape ``(d + 1, d + 1)``: row ``l`` (piece on ``[l, l + 1]``), column ``i``
        (power of ``sigma``); computed exactly in rationals, then rounded.
    """
    rows = []
    for l in range(degree + 1):
        coeffs = [Fraction(0)] * (degree + 1)
        for k in range(l + 1):  # truncated powers (l - k + sigma)^d, l - k >= 0
            base = Fraction((-1) ** k * comb(degree + 1, k), factorial(degree))
            for i in range(degree + 1):
                coeffs[i] += base * comb(degree, i) * Fraction(l - k) ** (degree - i)
        rows.append([float(c) for c in coeffs])
    return np.array(rows)


def reference_on_span(window: Any, degree: int, sigma: Any, knot_span_s: float) -> tuple[Any, Any, Any]:
    """``q*, qd*, qdd*`` on a span from the window ``[p_k, ..., p_{k-d}]`` (2 x (d+1)).

    ``window`` and ``sigma`` may be CasADi expressions; returns three 2 x 1 expressions.
    """
    pieces = basis_piece_coefficients(degree)
    T = knot_span_s
    q = qd = qdd = 0
    for l in range(degree + 1):
        c = pieces[l]
        b0 = sum(c[i] * sigma**i for i in range(degree + 1))
        b1 = sum(i * c[i] * sigma ** (i - 1) for i in range(1, degree + 1))
        b2 = sum(i * (i - 1) * c[i] * sigma ** (i - 2) for i in range(2, degree + 1))
        col = window[:, l]
        q = q + col * b0
        qd = qd + col * (b1 / T)
        qdd = qdd + col * (b2 / T**2)
    return q, qd, qdd


class ArmSpanMap:
    """The arm loop of Fig. 4 over one knot span, ``x_{k+1} = F(x_k, window)``.

    Parameters
    ----------
    plant : ArmParameters
        The true arm (with friction).
    model : ArmParameters
        The controller's model (friction ignored, as in eq. 15).
    degree : int
        Spline degree ``d``.
    knot_span_s : float
        ``T`` [s].
    kp, kv : float
        PD gains of eq. (16).

    Attributes
    ----------
    function : casadi.Function
        ``F(x[4], window[2 (d+1)]) -> x_next[4]``; the window is column-major
        ``[p_k; p_{k-1}; ...; p_{k-d}]``.
    jacobian : casadi.Function
        ``(x, window) -> (dF/dx [4x4], dF/dwindow [4 x 2(d+1)])``.
    """

    def __init__(
        self, plant: ArmParameters, model: ArmParameters, degree: int, knot_span_s: float,
        kp: float = PD_KP, kv: float = PD_KV,
    ) -> None:
        self.degree = degree
        self.knot_span_s = T = float(knot_span_s)
        x = ca.SX.sym("x", 4)
        w = ca.SX.sym("window", 2 * (degree + 1))
        t = ca.SX.sym("t")
        window = ca.reshape(w, 2, degree + 1)
        q, qd = x[0:2], x[2:4]
        q_ref, qd_ref, qdd_ref = reference_on_span(window, degree, t / T, T)
        v = pd_law(q, qd, q_ref, qd_ref, qdd_ref, kp, kv)
        tau = inverse_dynamics_torque(q, qd, v, model.without_friction())
        ode = ca.vertcat(qd, forward_dynamics(q, qd, tau, plant))
        integ = ca.integrator(
            "arm_span", "cvodes", {"x": x, "p": w, "t": t, "ode": ode}, 0.0, T,
            {"abstol": SPAN_ATOL, "reltol": SPAN_RTOL},
        )
        xm, wm = ca.MX.sym("x", 4), ca.MX.sym("window", 2 * (degree + 1))
        xf = integ(x0=xm, p=wm)["xf"]
        self.function = ca.Function("arm_span_map", [xm, wm], [xf], ["x", "window"], ["x_next"])
        self.jacobian = ca.Function(
            "arm_span_jacobian", [xm, wm], [ca.jacobian(xf, xm), ca.jacobian(xf, wm)], ["x", "window"], ["A", "B"]
        )

    def window(self, control_points: Any, k: int) -> Any:
        """``[p_k; p_{k-1}; ...; p_{k-d}]`` from a cyclic sequence (2 x N, numeric or MX)."""
        n = control_points.shape[1]
        return ca.vertcat(*[control_points[:, (k - l) % n] for l in range(self.degree + 1)])

    def step(self, x: Any, window: Any) -> Any:
        """``F(x, window)``."""
        return self.function(x, window)

    def jacobians(self, x: np.ndarray, window: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(dF/dx, dF/dwindow)`` at a point, as numpy arrays."""
        a, b = self.jacobian(x, window)
        return np.asarray(a), np.asarray(b)


def arm_span_map(
    plant: ArmParameters, model: ArmParameters, degree: int, knot_span_s: float, kp: Optional[float] = None,
    kv: Optional[float] = None,
) -> ArmSpanMap:
    """Convenience constructor with the case file's PD gains by default."""
    return ArmSpanMap(plant, model, degree, knot_span_s, PD_KP if kp is None else kp, PD_KV if kv is None else kv)
