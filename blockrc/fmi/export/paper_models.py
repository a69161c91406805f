"""The paper's controller without its plant, as a diagram to export.

``rc_controller`` is ``blockrc.paper.loops.rc_scheme`` with the arm cut out: the
arm's outputs q, qd become the inputs, the torque tau the output. The wiring is
the one of :func:`blockrc.systems.repetitive_control.repetitive_control` (which
takes a closed plant loop and so cannot leave the plant outside).
"""

from __future__ import annotations

import numpy as np

from ...blocks import FIR, Delay, Enable, Gain, InternalModel, SequenceSource, Sum, ZeroOrderHold
from ...framework.diagram import Diagram, DiagramBuilder
from ...paper.case import PaperCase
from ...robots.blocks import InverseDynamicsController
from ...splines import fir_coefficients
from ...systems import bspline_generator
from ...systems.repetitive_control import rc_timing


def rc_controller(
    case: PaperCase | None = None, gamma: float = 0.0, seed: int = 0, name: str = "rc_controller"
) -> Diagram:
    """Fig. 2 without the plant: inputs ``q``, ``qd`` [rad, rad/s], output ``tau`` [N m].

    Parameters
    ----------
    case : PaperCase, optional
        Default: the packaged case file.
    gamma, seed : float, int
        Uncertainty of the controller's arm model (as in ``run_case``).
    name : str
        Diagram name.

    Returns
    -------
    Diagram
        Inputs ``q`` (feeding the law and the sampler) and ``qd``; outputs ``tau``,
        the via-point error ``e`` and the control points ``p`` (held).
    """
    case = case or PaperCase.from_file()
    model = case.plant.with_uncertainty(gamma, seed)
    T, d, r = case.knot_span_s, case.degree, case.fir_r
    via = np.asarray(case.via_points, dtype=float)
    width, n_points = via.shape
    hold = case.hold_sequence(case.fir_control_points)
    timing = rc_timing(n_points, d, r)
    h = fir_coefficients(d, r)
    past = np.stack([via[:, (timing.advance - k) % n_points] for k in range(2 * r, 0, -1)])
    b = DiagramBuilder(name)
    gen = b.add(bspline_generator("generator", d, T, width, hold, max_derivative=2))
    ctrl = b.add(InverseDynamicsController("controller", model, "pd"))
    b.connect(gen.output("q"), ctrl.input("q_ref"))
    b.connect(gen.output("qd"), ctrl.input("qd_ref"))
    b.connect(gen.output("qdd"), ctrl.input("qdd_ref"))
    ref_now = b.add(SequenceSource("via_points", via, T))
    ref_ahead = b.add(SequenceSource("via_points_ahead", via, T, shift=timing.advance))
    sampler = b.add(ZeroOrderHold("sampler", T, width=width))
    err = b.add(Sum("error", "+-", width=width))
    gate = b.add(Enable("enable", T, (case.rc_on_cycle - 1) * case.period_s, width=width))
    gain = b.add(Gain("kp", case.kp, width=width))
    im = b.add(InternalModel("internal_model", n_points, T, width=width))
    corrected = b.add(Sum("corrected", "++", width=width))
    fir = b.add(FIR("fir", h, T, width=width, initial_inputs=past.reshape(-1)))
    b.connect(ref_now.output("y"), err.input("u0"))
    b.connect(sampler.output("y"), err.input("u1"))
    b.connect(err.output("y"), gate.input("u"))
    b.connect(gate.output("y"), gain.input("u"))
    if timing.correction_delay:
        delay = b.add(Delay("sync_delay", timing.correction_delay, T, width=width))
        b.connect(gain.output("y"), delay.input("u"))
        b.connect(delay.output("y"), im.input("u"))
    else:
        b.connect(gain.output("y"), im.input("u"))
    b.connect(ref_ahead.output("y"), corrected.input("u0"))
    b.connect(im.output("y"), corrected.input("u1"))
    b.connect(corrected.output("y"), fir.input("u"))
    b.connect(fir.output("y"), gen.input("p"))
    b.export_input(ctrl.input("q"), "q")
    b.export_input(ctrl.input("qd"), "qd")
    b.export_input(sampler.input("u"), "q")
    b.export_output(ctrl.output("tau"), "tau")
    b.export_output(err.output("y"), "e")
    b.export_output(fir.output("y"), "p")
    return b.build()
