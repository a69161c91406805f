"""Relay feedback oscillator: a relay with hysteresis around a first-order lag.

    y' = (u - y) / tau,   u = relay(-y)

The relay switches to +1 when -y rises through ``hysteresis`` and to -1 when it
falls through ``-hysteresis``, so y oscillates between -hysteresis and
+hysteresis with a closed-form half period tau * ln((1 + h) / (1 - h)).

    blockrc simulate models/relay_oscillator.py
"""

from __future__ import annotations

from blockrc import DiagramBuilder, Gain, Relay, TransferFunction

STOP_TIME = 5.0
SIGNALS = ["y", "u"]


def build(tau: float = 0.5, hysteresis: float = 0.2):
    """The loop; exported: the lag's output ``y`` and the relay's output ``u``."""
    b = DiagramBuilder("relay_oscillator")
    lag = b.add(TransferFunction("lag", [1.0], [float(tau), 1.0]))
    neg = b.add(Gain("neg", -1.0))
    relay = b.add(Relay("relay", float(hysteresis), -float(hysteresis), 1.0, -1.0, initially_on=True))
    b.connect(lag.output("y"), neg.input("u"))
    b.connect(neg.output("y"), relay.input("u"))
    b.connect(relay.output("y"), lag.input("u"))
    b.export_output(lag.output("y"), "y")
    b.export_output(relay.output("y"), "u")
    return b.build()
