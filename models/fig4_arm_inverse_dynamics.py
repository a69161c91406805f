"""Paper Fig. 4: the two-link arm with the inverse-dynamics controller and a cubic generator.

The cyclic via-points of the case file are turned into control points off-line
(the exact cyclic interpolation, the ``r -> infinity`` limit of eq. 3-4); a
sequence source plays them, one per knot span ``T``, into the B-spline generator
(zero-order hold and ``d = 3`` moving averages, Fig. 1), whose outputs
``q*, qd*, qdd*`` feed the inverse-dynamics controller

    tau = Mh(q) v + Ch(q, qd) qd + gh(q)                     (eq. 15)
    v   = qdd* + KV (qd* - qd) + KP (q* - q)                  (eq. 16, law "pd")
    v   = ... + KI integral(q* - q)                           (eq. 17, law "pid")

of the arm ``M(q) qdd + C(q, qd) qd + g(q) + D qd = tau`` (eq. 14 with the plant's
viscous friction D). The controller's model is drawn for ``--gamma G --seed S``
exactly as the case file says; with ``--gamma 0 --friction false`` the
linearisation is exact and the arm follows ``q*`` to the integrator's tolerance.

Run: ``blockrc simulate models/fig4_arm_inverse_dynamics.py --gamma 0.1``;
draw: ``blockrc draw models/fig4_arm_inverse_dynamics.py -o fig4.svg``.
"""

from __future__ import annotations

from blockrc import Diagram
from blockrc.paper import PaperCase
from blockrc.paper.loops import arm_loop
from blockrc.blocks import SequenceSource
from blockrc.framework.diagram import DiagramBuilder

#: Ten cycles of tau = 9 T = 4.5 s.
STOP_TIME = 45.0
SIGNALS = ["q", "q_ref", "tau"]
#: How ``blockrc report`` linearises it: from the control points into the arm loop
#: (p -> q at the knots is the generator's P(z) of eq. 12 when the model is exact).
LINEARIZATION = {"input_at": "robot_with_inverse_dynamics.p", "time_s": 0.0, "outputs": ["q"]}


def build(
    gamma: float = 0.0, seed: int = 0, law: str = "pd", knot_span_s: float = 0.5, friction: bool = True,
) -> Diagram:
    """The loop of Fig. 4 fed with the exact control points.

    Parameters
    ----------
    gamma, seed : float, int
        Uncertainty level of the controller's model and the seed of its draw.
    law : {"pd", "pid"}
        Tracking law (eq. 16 or 17).
    knot_span_s : float
        Knot span ``T`` [s].
    friction : bool
        Keep the plant's viscous friction (the controller's model never has it).
    """
    case = PaperCase.from_file().with_knot_span(knot_span_s)
    if not friction:
        case = case.without_friction()
    model = case.plant.with_uncertainty(gamma, seed)
    hold = case.hold_sequence(case.exact_control_points)
    b = DiagramBuilder("fig4_arm_inverse_dynamics")
    points = b.add(SequenceSource("control_points", hold, case.knot_span_s, unit="rad"))
    loop = b.add(arm_loop(case, model, law, hold, name="robot_with_inverse_dynamics"))
    b.connect(points.output("y"), loop.input("p"))
    for out in loop.output_names:
        b.export_output(loop.output(out), out)
    return b.build()
