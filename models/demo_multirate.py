"""A sampled-data PI loop around a first-order plant, with a slower monitor.

The plant is a first-order lag ``G(s) = K / (tau s + 1)``, simulated in
continuous time. A digital controller runs every ``T = 0.1 s``: it samples the
error ``e = r - y`` (zero-order hold) and computes the PI law

    x_{k+1} = x_k + T e_k,    u_k = Ki x_k + (Kp + Ki T) e_k

(the integral includes the current sample), held until the next sample. A monitor
task samples ``y`` every 0.25 s, offset by 0.05 s: it fires between control samples at
0.05 s, 0.55 s, ... and together with the control task at 0.3 s, 0.8 s, ... (the
documented order of simultaneous events applies). Two rates, one continuous block,
two subsystems.

With ``Ki / Kp = 1 / tau`` the PI zero cancels the plant pole and the loop behaves
like a first-order system of time constant ``tau / (K Kp)`` (0.25 s here), delayed
by the sampling. Sampled at ``t_k = k T`` the loop is exact in discrete time:
``y_{k+1} = a y_k + K (1 - a) u_k`` with ``a = exp(-T / tau)``.

Run it with ``blockrc simulate models/demo_multirate.py``; change a gain with
``--kp 0.8``, the period with ``--period-s 0.2``.
"""

from __future__ import annotations

from blockrc import (
    Constant,
    Diagram,
    DiagramBuilder,
    DiscreteStateSpace,
    Sum,
    TransferFunction,
    ZeroOrderHold,
)

STOP_TIME = 3.0
SIGNALS = ["y", "u", "y_monitor"]


def controller(period_s: float, kp: float, ki: float) -> Diagram:
    """The digital PI controller: inputs r and y, output u (held)."""
    b = DiagramBuilder("controller")
    error = b.add(Sum("error", "+-"))
    sampler = b.add(ZeroOrderHold("sampler", period_s))
    pi = b.add(DiscreteStateSpace("pi", 1.0, period_s, ki, kp + ki * period_s, period_s=period_s))
    b.connect(error.output("y"), sampler.input("u"))
    b.connect(sampler.output("y"), pi.input("u"))
    b.export_input(error.input("u0"), "r")
    b.export_input(error.input("u1"), "y")
    b.export_output(pi.output("y"), "u")
    return b.build()


def build(
    kp: float = 1.0,
    ki: float = 2.0,
    period_s: float = 0.1,
    plant_gain: float = 2.0,
    plant_tau_s: float = 0.5,
    reference: float = 1.0,
) -> Diagram:
    """The closed loop: reference -> controller -> plant, plus the monitor sampler."""
    b = DiagramBuilder("demo_multirate")
    r = b.add(Constant("reference", reference))
    ctrl = b.add(controller(period_s, kp, ki))
    plant = b.add(TransferFunction("plant", [plant_gain], [plant_tau_s, 1.0]))
    monitor = b.add(ZeroOrderHold("monitor", 0.25, 0.05))
    b.connect(r.output("y"), ctrl.input("r"))
    b.connect(plant.output("y"), ctrl.input("y"))
    b.connect(ctrl.output("u"), plant.input("u"))
    b.connect(plant.output("y"), monitor.input("u"))
    b.export_output(plant.output("y"), "y")
    b.export_output(ctrl.output("u"), "u")
    b.export_output(monitor.output("y"), "y_monitor")
    return b.build()
