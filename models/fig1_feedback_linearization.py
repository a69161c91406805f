"""Paper Fig. 1: feedback linearization plus a B-spline generator on an input-affine plant.

The plant is a generic third-order single-input single-output system in the
input-affine form of eq. (5)-(6),

    x1' = x2
    x2' = x3 + x1^2
    x3' = -x1^3 + (2 + cos x1) u,        y = x1,

of relative degree n = 3 everywhere (``L_g L_f^2 h = 2 + cos x1 > 0``). Its
linearising law is derived symbolically by :mod:`blockrc.symbolic` (Lie
derivatives, relative degree at x0) and built as two CasADi blocks:

    v = y_r''' + sum_i alpha_i (y_r^(i) - L_f^i h(x))   (tracking law, eq. 9)
    u = (v - L_f^3 h(x)) / (L_g L_f^2 h(x))             (linearising law, eq. 8)

with the ``alpha_i`` placing all three error poles at ``--pole`` (eq. 10). The
reference ``y_r`` and its derivatives up to ``y_r'''`` come from the cubic
B-spline generator (d = 3 >= n, so no derivative is missing), fed with the
control points computed from the via-points: off-line by the exact cyclic solve
(default), or online by the FIR H(z) of eq. (3)-(4) (``--online``). The plant
starts on the reference, so the output follows the generated spline exactly.

Run: ``blockrc simulate models/fig1_feedback_linearization.py``.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from blockrc import CasadiBlock, Diagram, DiagramBuilder, Mux, SequenceSource
from blockrc.blocks import FIR
from blockrc.splines import cyclic_control_points, fir_coefficients, fir_control_points, via_point_lag
from blockrc.symbolic import lie_derivative, relative_degree, tracking_coefficients
from blockrc.systems import bspline_generator, derivative_names, steady_state_signal

STOP_TIME = 9.0
SIGNALS = ["y", "y_ref", "u"]

#: Cyclic via-points of the output [-], one per knot span.
VIA_POINTS = np.array([[0.0, 0.6, 1.2, 1.0, 0.4, -0.3, -0.9, -0.7, -0.3]])
DEGREE = 3
FIR_R = 4


def plant_equations() -> tuple[ca.SX, ca.SX, ca.SX, ca.SX]:
    """``f(x), g(x), h(x)`` and the state symbol ``x`` of the input-affine plant."""
    x = ca.SX.sym("x", 3)
    f = ca.vertcat(x[1], x[2] + x[0] ** 2, -x[0] ** 3)
    g = ca.vertcat(0, 0, 2 + ca.cos(x[0]))
    return f, g, x[0], x


def controller(pole: float) -> Diagram:
    """Eq. (9) and eq. (8) as two CasADi blocks; inputs ``x`` and ``y_ref_derivs``, output ``u``."""
    f, g, h, x = plant_equations()
    (n,) = relative_degree(f, g, h, x, np.zeros(3))
    alpha = tracking_coefficients([pole] * n)
    yref = ca.SX.sym("y_ref_derivs", n + 1)
    v = yref[n] + sum(float(alpha[i]) * (yref[i] - lie_derivative(h, f, x, i)) for i in range(n))
    v_sym = ca.SX.sym("v")
    u = (v_sym - lie_derivative(h, f, x, n)) / lie_derivative(lie_derivative(h, f, x, n - 1), g, x)
    b = DiagramBuilder("feedback_linearization")
    tracking = b.add(CasadiBlock("tracking_law_eq9", {"v": v}, inputs={"x": x, "y_ref_derivs": yref}))
    linearising = b.add(CasadiBlock("linearizing_law_eq8", {"u": u}, inputs={"x": x, "v": v_sym}))
    b.connect(tracking.output("v"), linearising.input("v"))
    b.export_input(tracking.input("y_ref_derivs"), "y_ref_derivs")
    b.export_input(tracking.input("x"), "x")
    b.export_input(linearising.input("x"), "x")
    b.export_output(linearising.output("u"), "u")
    return b.build()


def plant(x0: np.ndarray) -> CasadiBlock:
    """The input-affine plant ``x' = f(x) + g(x) u``, outputs ``y = h(x)`` and the state ``x``."""
    f, g, h, x = plant_equations()
    u = ca.SX.sym("u")
    return CasadiBlock("plant", {"y": h, "x": x}, inputs={"u": u}, state=x, derivative=f + g * u, x0=x0)


def build(knot_span_s: float = 0.5, pole: float = -8.0, online: bool = False) -> Diagram:
    """Fig. 1: via-points -> control points -> generator -> feedback linearization -> plant.

    Parameters
    ----------
    knot_span_s : float
        Knot span ``T`` [s]; the cycle lasts ``9 T``.
    pole : float
        The triple root of the error dynamics (eq. 10), negative.
    online : bool
        Compute the control points online with the FIR H(z) (r = 4) instead of
        the exact cyclic solve.
    """
    T = float(knot_span_s)
    m = int(via_point_lag(DEGREE))
    n_points = VIA_POINTS.shape[1]
    b = DiagramBuilder("fig1_feedback_linearization")
    if online:
        advance = m + FIR_R
        past = np.stack([VIA_POINTS[:, (advance - l) % n_points] for l in range(2 * FIR_R, 0, -1)])
        via = b.add(SequenceSource("via_points", VIA_POINTS, T, shift=advance))
        to_control_points = b.add(FIR("control_points_H_z", fir_coefficients(DEGREE, FIR_R), T,
                                      initial_inputs=past.reshape(-1)))
        b.connect(via.output("y"), to_control_points.input("u"))
        held = np.roll(fir_control_points(VIA_POINTS, DEGREE, FIR_R), -m, axis=1)
        points = to_control_points.output("y")
    else:
        held = np.roll(cyclic_control_points(VIA_POINTS, DEGREE), -m, axis=1)
        source = b.add(SequenceSource("control_points", held, T))
        points = source.output("y")
    gen = b.add(bspline_generator("generator", DEGREE, T, 1, held))
    y0 = [float(steady_state_signal(held, DEGREE, i, T)(0.0)[0]) for i in range(3)]
    arm = b.add(plant(np.array([y0[0], y0[1], y0[2] - y0[0] ** 2])))
    derivs = b.add(Mux("reference_derivatives", [1] * (DEGREE + 1)))
    ctrl = b.add(controller(pole))
    b.connect(points, gen.input("p"))
    for i, name in enumerate(derivative_names(DEGREE)):
        b.connect(gen.output(name), derivs.input(f"u{i}"))
    b.connect(derivs.output("y"), ctrl.input("y_ref_derivs"))
    b.connect(arm.output("x"), ctrl.input("x"))
    b.connect(ctrl.output("u"), arm.input("u"))
    b.export_output(arm.output("y"), "y")
    b.export_output(gen.output("q"), "y_ref")
    b.export_output(ctrl.output("u"), "u")
    return b.build()
