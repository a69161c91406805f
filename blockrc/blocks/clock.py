"""Clock source: the simulation time."""

from __future__ import annotations

from ..framework.block import LeafBlock
from ..framework.sample_time import Continuous


class Clock(LeafBlock):
    """Clock source: outputs the simulation time.

    Ports
    -----
    y : output, width 1

    Equations
    ---------
    y(t) = t

    Timing: continuous.

    Parameters
    ----------
    name : str
        Block name.
    """

    def __init__(self, name: str) -> None:
        super().__init__(name)
        self.declare_output("y", lambda t, x, u, p: t, width=1, depends_on=())
        self.declare_sample_time(Continuous())
