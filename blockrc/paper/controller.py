"""The paper's controller without its plant, as a diagram to export.

``rc_controller`` is ``blockrc.paper.loops.rc_scheme`` with the arm cut out: the
arm's outputs q, qd become the inputs, the torque tau the output. The discrete
part is :func:`blockrc.systems.repetitive_control.add_learning_loop`, the same as
in :func:`~blockrc.systems.repetitive_control.repetitive_control`.
"""

from __future__ import annotations

import numpy as np

from ..framework.diagram import Diagram, DiagramBuilder
from .case import PaperCase
from ..robots.blocks import InverseDynamicsController
from ..systems import bspline_generator
from ..systems.repetitive_control import add_learning_loop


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
    T, d = case.knot_span_s, case.degree
    width = np.asarray(case.via_points).shape[0]
    hold = case.hold_sequence(case.fir_control_points)
    b = DiagramBuilder(name)
    gen = b.add(bspline_generator("generator", d, T, width, hold, max_derivative=2))
    ctrl = b.add(InverseDynamicsController("controller", model, "pd"))
    b.connect(gen.output("q"), ctrl.input("q_ref"))
    b.connect(gen.output("qd"), ctrl.input("qd_ref"))
    b.connect(gen.output("qdd"), ctrl.input("qdd_ref"))
    ports = add_learning_loop(
        b, case.via_points, T, d, case.fir_r, case.kp, (case.rc_on_cycle - 1) * case.period_s
    )
    b.connect(ports.control_points, gen.input("p"))
    b.export_input(ctrl.input("q"), "q")
    b.export_input(ctrl.input("qd"), "qd")
    b.export_input(ports.measured, "q")
    b.export_output(ctrl.output("tau"), "tau")
    b.export_output(ports.error, "e")
    b.export_output(ports.control_points, "p")
    return b.build()
