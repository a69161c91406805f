"""Pulse train: a rectangular wave from time events."""

from __future__ import annotations

from typing import Any

import casadi as ca

from ..errors import ParameterError
from ..framework.block import LeafBlock
from ..framework.checks import check_real


class PulseTrain(LeafBlock):
    """Rectangular pulses: ``amplitude`` for ``width_s`` every ``period_s``.

    Ports
    -----
    y : output, width 1

    Equations
    ---------
    y(t) = amplitude  for delay + k period <= t < delay + k period + width,
    y(t) = 0          otherwise (k = 0, 1, 2, ...)

    Timing: time events at every edge. The discrete state counts the edges
    passed, and edge ``n`` lies at ``delay + (n // 2) period + (n % 2) width``,
    computed from the integer ``n`` (no drift over many periods). The period need
    not be commensurate with any sample time.

    Parameters
    ----------
    name : str
        Block name.
    period_s, width_s : float
        Period and pulse width [s], ``0 < width_s < period_s``.
    amplitude : float
        Pulse height. Default 1.
    delay_s : float
        Time of the first rising edge [s], >= 0. Default 0.

    Examples
    --------
    >>> PulseTrain("p", 1.0, 0.25).time_events[0].name
    'edge'
    """

    def __init__(self, name: str, period_s: float, width_s: float, amplitude: float = 1.0, delay_s: float = 0.0) -> None:
        super().__init__(name)
        period = check_real(period_s, name, "period_s", positive=True)
        width = check_real(width_s, name, "width_s", positive=True)
        delay = check_real(delay_s, name, "delay_s")
        if width >= period:
            raise ParameterError("width_s must be below period_s", block=name, parameter="width_s",
                                 expected=f"< {period}", found=width)
        if delay < 0:
            raise ParameterError("delay_s must not be negative", block=name, parameter="delay_s", found=delay)
        self.declare_parameter("amplitude", check_real(amplitude, name, "amplitude"))
        self.declare_discrete_state([0.0])

        def edge(t: Any, x: Any, p: Any) -> Any:
            n = x.discrete[0]
            return delay + ca.floor(n / 2) * period + ca.fmod(n, 2) * width

        self.declare_output("y", lambda t, x, u, p: ca.fmod(x.discrete[0], 2) * p["amplitude"], depends_on=())
        self.declare_time_event("edge", edge, update=lambda t, x, u, p: x.discrete + 1)
