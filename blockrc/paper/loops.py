"""The paper's diagrams: Fig. 4 (arm loop) and Fig. 2 (repetitive scheme)."""

from __future__ import annotations

from typing import Optional, Union

import numpy as np

from ..blocks import SequenceSource
from ..errors import DiagramError
from ..framework.block import Block
from ..framework.diagram import Diagram, DiagramBuilder
from ..robots import ArmParameters
from ..robots.blocks import InverseDynamicsController, TwoLinkArm
from ..systems import bspline_generator, steady_state_signal
from ..systems.repetitive_control import repetitive_control
from .case import PaperCase


def arm_loop(
    case: PaperCase,
    model: ArmParameters,
    law: str,
    hold_sequence: np.ndarray,
    name: str = "arm_loop",
    plant: Optional[Union[ArmParameters, Block]] = None,
) -> Diagram:
    """Fig. 4: B-spline generator, inverse-dynamics controller and the arm.

    The generator starts in the periodic steady state of ``hold_sequence`` and the
    arm starts on the generator's reference: ``q(0) = q*(0)``, ``qd(0) = qd*(0)``
    (:func:`initial_arm_state`).

    Ports: input ``p`` (control points, width 2); outputs ``q``, ``qd`` (the arm),
    ``q_ref`` (the generator), ``tau`` (the torques).

    Parameters
    ----------
    plant : ArmParameters or Block, optional
        The true arm: parameters of a :class:`~blockrc.robots.blocks.TwoLinkArm`
        (default ``case.plant``), or any block or subsystem with input ``tau``
        (width 2) and outputs ``q``, ``qd`` (width 2) that replaces it, e.g. an
        FMU; such a block must itself start at :func:`initial_arm_state`.
    """
    T = case.knot_span_s
    b = DiagramBuilder(name)
    gen = b.add(bspline_generator("generator", case.degree, T, 2, hold_sequence, max_derivative=2))
    ctrl = b.add(InverseDynamicsController("controller", model, law))
    if isinstance(plant, Block):
        arm = b.add(_checked_plant_block(plant))
    else:
        q0, qd0 = initial_arm_state(case, hold_sequence)
        arm = b.add(TwoLinkArm("arm", plant or case.plant, q0, qd0))
    b.connect(gen.output("q"), ctrl.input("q_ref"))
    b.connect(gen.output("qd"), ctrl.input("qd_ref"))
    b.connect(gen.output("qdd"), ctrl.input("qdd_ref"))
    b.connect(arm.output("q"), ctrl.input("q"))
    b.connect(arm.output("qd"), ctrl.input("qd"))
    b.connect(ctrl.output("tau"), arm.input("tau"))
    b.export_input(gen.input("p"), "p")
    b.export_output(arm.output("q"), "q")
    b.export_output(arm.output("qd"), "qd")
    b.export_output(gen.output("q"), "q_ref")
    b.export_output(ctrl.output("tau"), "tau")
    return b.build()


def initial_arm_state(case: PaperCase, hold_sequence: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(q*(0), qd*(0))`` of the generator started in the steady state of ``hold_sequence`` [rad, rad/s]."""
    T = case.knot_span_s
    q0 = steady_state_signal(hold_sequence, case.degree, 0, T)(0.0)
    qd0 = steady_state_signal(hold_sequence, case.degree, 1, T)(0.0)
    return q0, qd0


def _checked_plant_block(block: Block) -> Block:
    inputs = set(getattr(block, "input_names", ()))
    outputs = set(getattr(block, "output_names", ()))
    if "tau" not in inputs or not {"q", "qd"} <= outputs:
        raise DiagramError(
            "a replacement plant needs input 'tau' and outputs 'q', 'qd'", block=getattr(block, "name", repr(block)),
            expected="inputs ['tau'], outputs ['q', 'qd'] (width 2 each)",
            found=f"inputs {sorted(inputs)}, outputs {sorted(outputs)}",
        )
    return block


def pid_scheme(
    case: PaperCase, model: ArmParameters, name: str = "pid_scheme", plant: Optional[Union[ArmParameters, Block]] = None,
) -> Diagram:
    """Integral scheme: PID law (17) tracking the exact spline, no learning."""
    hold = case.hold_sequence(case.exact_control_points)
    b = DiagramBuilder(name)
    src = b.add(SequenceSource("control_points", hold, case.knot_span_s, unit="rad"))
    loop = b.add(arm_loop(case, model, "pid", hold, plant=plant))
    b.connect(src.output("y"), loop.input("p"))
    for out in loop.output_names:
        b.export_output(loop.output(out), out)
    return b.build()


def rc_scheme(
    case: PaperCase, model: ArmParameters, name: str = "rc_scheme", correction_shift: int = 0,
    plant: Optional[Union[ArmParameters, Block]] = None, kp: Optional[float] = None,
) -> Diagram:
    """Fig. 2: PD law (16) inside the repetitive loop, learning from cycle ``rc_on_cycle``.

    ``plant`` as in :func:`arm_loop`; ``correction_shift`` misaligns the correction
    by that many via-points (for the divergence test); ``kp`` overrides ``case.kp``.
    """
    hold = case.hold_sequence(case.fir_control_points)
    loop = arm_loop(case, model, "pd", hold, plant=plant)
    return repetitive_control(
        name, loop, case.via_points, case.knot_span_s, case.degree, case.fir_r,
        kp=case.kp if kp is None else kp,
        enable_at_s=(case.rc_on_cycle - 1) * case.period_s, correction_shift=correction_shift,
    )
