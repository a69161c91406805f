"""A cheap model for sweep tests: a constant through a gain into a first-order lag.

    y' = (K u - y) / tau,  y(0) = 0   =>   y(t) = K u (1 - exp(-t / tau))

``tau_s`` is a build option (a new diagram per value); the gain's ``K`` is a block
parameter, swept through the context as ``gain.K``.
"""

from blockrc import Constant, Diagram, DiagramBuilder, Gain, Integrator, Sum

STOP_TIME = 1.0
SIGNALS = ["y"]


def build(tau_s: float = 0.5, u: float = 1.0) -> Diagram:
    b = DiagramBuilder("cheap_lag")
    source = b.add(Constant("u", u))
    gain = b.add(Gain("gain", 1.0))
    error = b.add(Sum("error", "+-"))
    rate = b.add(Gain("rate", 1.0 / tau_s))
    lag = b.add(Integrator("lag"))
    b.connect(source.output("y"), gain.input("u"))
    b.connect(gain.output("y"), error.input("u0"))
    b.connect(lag.output("y"), error.input("u1"))
    b.connect(error.output("y"), rate.input("u"))
    b.connect(rate.output("y"), lag.input("u"))
    b.export_output(lag.output("y"), "y")
    return b.build()
