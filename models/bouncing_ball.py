"""A bouncing ball: a state event (impact) with a reset, and a rest rule.

The ball falls from ``h0`` under gravity; at each impact (the height crosses zero
downwards) its velocity is reversed and scaled by the restitution ``e``. Without a
rest rule the impacts accumulate at a finite time (Zeno); here the ball comes to
rest when it would leave the floor slower than ``rest_speed`` (0 disables the
rule, and the run then ends in a ``ZenoError`` at the accumulation point).

    blockrc simulate models/bouncing_ball.py
    blockrc simulate models/bouncing_ball.py --e 0.9 --rest_speed 0.05
"""

from __future__ import annotations

import casadi as ca

from blockrc import DiagramBuilder, LeafBlock

STOP_TIME = 10.0
SIGNALS = ["h", "v"]


class BouncingBall(LeafBlock):
    """Point mass above a floor, with impacts and a rest rule.

    Ports
    -----
    h : output -- height [m];  v : output -- velocity [m/s]

    Equations
    ---------
    h' = v, v' = -g while flying; at an impact (h falls through 0):
    v+ = -e v-, h+ = 0, and the ball rests (h = v = 0 from then on) if e |v-| < rest_speed.

    Timing: continuous, one witness ``impact`` (h, falling).

    Parameters
    ----------
    name : str
    h0, e, g, rest_speed : float
        Initial height [m], restitution, gravity [m/s^2], rest speed [m/s].
    """

    def __init__(self, name: str, h0: float = 1.0, e: float = 0.8, g: float = 9.81, rest_speed: float = 0.01) -> None:
        super().__init__(name)
        for key, value in (("e", e), ("g", g), ("rest_speed", rest_speed)):
            self.declare_parameter(key, value)
        self.declare_discrete_state([0.0])  # 1 once the ball rests
        flying = lambda x: 1 - x.discrete[0]  # noqa: E731
        self.declare_continuous_state(
            [h0, 0.0], lambda t, x, u, p: flying(x) * ca.vertcat(x.continuous[1], -p["g"])
        )
        self.declare_output("h", lambda t, x, u, p: x.continuous[0], depends_on=())
        self.declare_output("v", lambda t, x, u, p: x.continuous[1], depends_on=())

        def rests(x, p):
            return p["e"] * ca.fabs(x.continuous[1]) < p["rest_speed"]

        self.declare_witness(
            "impact", lambda t, x, u, p: x.continuous[0], "falling",
            reset=lambda t, x, u, p: ca.vertcat(0, ca.if_else(rests(x, p), 0, -p["e"] * x.continuous[1])),
            update=lambda t, x, u, p: ca.if_else(rests(x, p), 1, x.discrete),
        )


def build(h0: float = 1.0, e: float = 0.8, g: float = 9.81, rest_speed: float = 0.01):
    """The ball alone, its height and velocity exported."""
    b = DiagramBuilder("bouncing_ball")
    ball = b.add(BouncingBall("ball", float(h0), float(e), float(g), float(rest_speed)))
    b.export_output(ball.output("h"), "h")
    b.export_output(ball.output("v"), "v")
    return b.build()
