"""Relay with hysteresis."""

from __future__ import annotations

import casadi as ca

from ..errors import ParameterError
from ..framework.block import LeafBlock
from ..framework.checks import check_flag, check_real


class Relay(LeafBlock):
    """Two-valued switch with hysteresis, switching at located zero crossings.

    Ports
    -----
    u : input, width 1
    y : output, width 1

    Equations
    ---------
    The relay is *on* or *off* (discrete state ``s``). It switches on when ``u``
    rises through ``on_point`` and off when ``u`` falls through ``off_point``
    (``off_point <= on_point``); ``y = on_value`` when on, ``off_value`` when off.
    Between switchings ``y`` is constant.

    Timing: continuous-time events: two witnesses, ``switch_on`` (``u - on_point``,
    rising) and ``switch_off`` (``u - off_point``, falling), located by the
    scheduler to ``event_tol_s``; each sets ``s``. ``y`` has feedthrough from
    ``s`` only, so a relay in a loop is no algebraic loop.

    Parameters
    ----------
    name : str
        Block name.
    on_point, off_point : float
        Switching thresholds, ``off_point <= on_point``. Defaults 0.5 and -0.5.
    on_value, off_value : float
        Outputs. Defaults 1 and -1.
    initially_on : bool
        State at the start. Default False.

    Examples
    --------
    >>> [w.name for w in Relay("r", 0.1, -0.1).witnesses]
    ['switch_on', 'switch_off']
    """

    def __init__(
        self, name: str, on_point: float = 0.5, off_point: float = -0.5, on_value: float = 1.0,
        off_value: float = -1.0, initially_on: bool = False,
    ) -> None:
        super().__init__(name)
        on = check_real(on_point, name, "on_point")
        off = check_real(off_point, name, "off_point")
        if off > on:
            raise ParameterError(
                "off_point above on_point", block=name, parameter="off_point", expected=f"<= on_point = {on}", found=off
            )
        self.declare_parameter("on_point", on)
        self.declare_parameter("off_point", off)
        self.declare_parameter("on_value", check_real(on_value, name, "on_value"))
        self.declare_parameter("off_value", check_real(off_value, name, "off_value"))
        self.declare_input("u", 1)
        self.declare_discrete_state([1.0 if check_flag(initially_on, name, 'initially_on') else 0.0])
        self.declare_output(
            "y", lambda t, x, u, p: ca.if_else(x.discrete[0] > 0.5, p["on_value"], p["off_value"]), depends_on=()
        )
        self.declare_witness(
            "switch_on", lambda t, x, u, p: u[0] - p["on_point"], "rising", update=lambda t, x, u, p: ca.DM([1.0])
        )
        self.declare_witness(
            "switch_off", lambda t, x, u, p: u[0] - p["off_point"], "falling", update=lambda t, x, u, p: ca.DM([0.0])
        )
