"""Unit delay: one sample period of delay."""

from __future__ import annotations

from typing import Any, Optional

from ..framework.block import LeafBlock
from ..framework.ports import SameAs
from ..framework.sample_time import TimeLike
from ..framework.checks import signal_width


class UnitDelay(LeafBlock):
    """Delays a sampled signal by one period (z^-1).

    Ports
    -----
    u : input, width n
    y : output, width n (no direct feedthrough)

    Equations
    ---------
    y_k = x_k,  x_{k+1} = u_k,  x_0 = initial

    Timing: periodic(period, offset); the output is held between hits.

    Parameters
    ----------
    name : str
        Block name.
    period_s, offset_s : float
        Sample period and offset [s].
    initial : float or array_like
        Output until the first update (its length sets the width). Default 0.
    width : int, optional
        Signal width, if ``initial`` is a scalar to broadcast.

    Examples
    --------
    >>> UnitDelay("z1", 0.01, initial=[1.0, 2.0]).outputs[0].width
    2
    """

    def __init__(
        self, name: str, period_s: TimeLike, offset_s: TimeLike = 0, initial: Any = 0.0, width: Optional[int] = None
    ) -> None:
        super().__init__(name)
        w, x0 = signal_width(initial, width, name)
        self.declare_input("u", w)
        self.declare_discrete_state(x0)
        self.declare_periodic_update(period_s, offset_s, lambda t, x, u, p: u[0])
        self.declare_output("y", lambda t, x, u, p: x.discrete, width=w, depends_on=(), unit=SameAs("u"))
