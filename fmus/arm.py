"""The paper's two-link arm as an FMU: input tau (2), outputs q, qd (2 each).

Parameters J, d, m, lc, l (pairs) and g0 are tunable FMI parameters. Units,
bounds (lengths, masses, inertias and friction at least 0) and the names of the
state (``arm.q``, ``arm.qd``) are declared by ``TwoLinkArm`` itself.
Built by ``blockrc export fmus/arm.py --fmi-version 2|3 --fmi-type me|cs|both``.
"""

from blockrc.framework.diagram import DiagramBuilder
from blockrc.robots.blocks import TwoLinkArm

#: Keywords of :func:`blockrc.fmi.export.export_fmu` for this model.
FMU_EXPORT = {
    "parameters": [f"arm.{name}" for name in ("J", "d", "m", "lc", "l", "g0")],
    "description": "two-link planar arm, paper eq. (14) with viscous friction",
    "output_derivatives": True,
    "stop_time_s": 2.0,
    "step_size_s": 0.01,
}


def build(q1: float = 0.1, q2: float = -0.2):
    """The arm alone, starting at rest at ``(q1, q2)`` [rad]."""
    b = DiagramBuilder("arm_model")
    arm = b.add(TwoLinkArm("arm", q0=(q1, q2)))
    b.export_input(arm.input("tau"), "tau")
    b.export_output(arm.output("q"), "q")
    b.export_output(arm.output("qd"), "qd")
    return b.build()
