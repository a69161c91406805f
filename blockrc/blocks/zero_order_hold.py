"""Zero-order hold (sample and hold)."""

from __future__ import annotations

from typing import Optional

from ..framework.block import LeafBlock
from ..framework.ports import SameAs
from ..framework.sample_time import TimeLike


class ZeroOrderHold(LeafBlock):
    """Sample-and-hold at a fixed period.

    Ports
    -----
    u : input, width n (inferred)
    y : output, width n

    Equations
    ---------
    y(t) = u(t_k) for t_k <= t < t_{k+1},  t_k = offset + k period

    Timing: periodic(period, offset); the output at t_k already shows u(t_k)
    (feedthrough at the hit); before the first hit the output is 0.

    Parameters
    ----------
    name : str
        Block name.
    period_s, offset_s : float
        Sample period and offset [s].
    width : int, optional
        Signal width (default: inferred).
    """

    def __init__(self, name: str, period_s: TimeLike, offset_s: TimeLike = 0, width: Optional[int] = None) -> None:
        super().__init__(name)
        self.declare_input("u", width)
        self.declare_periodic_update(period_s, offset_s)
        self.declare_output("y", lambda t, x, u, p: u[0], width=SameAs("u"), unit=SameAs("u"))
