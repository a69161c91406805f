"""Sampled gate that opens at a given instant."""

from __future__ import annotations

from typing import Optional

import casadi as ca

from ..framework.block import LeafBlock
from ..framework.ports import SameAs
from ..framework.sample_time import TimeLike
from ..framework.checks import check_real


class Enable(LeafBlock):
    """Discrete gate: passes its input from ``on_time_s`` on, zero before.

    Ports
    -----
    u : input, width n (inferred)
    y : output, width n

    Equations
    ---------
    y_k = u_k if t_k >= on_time_s else 0

    Timing: periodic(period, offset); feedthrough at the hit. The comparison is made
    on the exact sample instant, so an ``on_time_s`` equal to a hit opens at that hit.

    Parameters
    ----------
    name : str
        Block name.
    period_s, offset_s : float
        Sample period and offset [s].
    on_time_s : float
        First instant at which the input passes [s].
    width : int, optional
        Signal width (default: inferred).
    """

    def __init__(
        self, name: str, period_s: TimeLike, on_time_s: float, offset_s: TimeLike = 0, width: Optional[int] = None
    ) -> None:
        super().__init__(name)
        on = check_real(on_time_s, name, "on_time_s")
        self.declare_input("u", width)
        self.declare_parameter("on_time_s", on)
        self.declare_periodic_update(period_s, offset_s)
        # half a nanosecond of slack: hits are exact, the float on_time may not be
        self.declare_output(
            "y", lambda t, x, u, p: ca.if_else(t >= p["on_time_s"] - 5e-10, u[0], 0 * u[0]), width=SameAs("u"),
            unit=SameAs("u"),
        )
