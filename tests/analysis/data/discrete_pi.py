"""A discrete PI controller around a discretised first-order plant (for ``blockrc report``)."""

import control

from blockrc import DiagramBuilder, DiscreteStateSpace, Sum
from blockrc.blocks import DiscreteTransferFunction

PERIOD_S = 0.1


def build(kp: float = 0.5, ki: float = 2.0):
    plant = control.c2d(control.tf([1.0], [0.5, 1.0]), PERIOD_S)
    b = DiagramBuilder("discrete_pi")
    error = b.add(Sum("error", "+-", width=1))
    pi = b.add(DiscreteStateSpace("pi", 1.0, PERIOD_S, ki, kp + ki * PERIOD_S, period_s=PERIOD_S))
    g = b.add(DiscreteTransferFunction("plant", plant))
    b.connect(error.output("y"), pi.input("u"))
    b.connect(pi.output("y"), g.input("u"))
    b.connect(g.output("y"), error.input("u1"))
    b.export_input(error.input("u0"), "r")
    b.export_output(g.output("y"), "y")
    return b.build()
