"""Hit crossing: counts the crossings of a level and makes the solver land on them."""

from __future__ import annotations

from ..framework.block import LeafBlock
from ..framework.checks import check_real


class HitCrossing(LeafBlock):
    """Locates every crossing of ``u`` through ``level`` and counts them.

    Ports
    -----
    u : input, width 1
    count : output, width 1 -- crossings so far (no feedthrough)

    Equations
    ---------
    A witness ``g = u - level`` in ``direction``; at each crossing ``count``
    increases by one. Integration intervals end at the crossings, so blocks fed
    by ``u`` never see the crossing inside a solver step.

    Timing: a continuous-time event (state event) per crossing.

    Parameters
    ----------
    name : str
        Block name.
    level : float
        The level crossed. Default 0.
    direction : {"rising", "falling", "both"}
        Which crossings count. Default "both".

    Examples
    --------
    >>> HitCrossing("hc", 1.0, "rising").witnesses[0].direction.value
    'rising'
    """

    def __init__(self, name: str, level: float = 0.0, direction: str = "both") -> None:
        super().__init__(name)
        self.declare_parameter("level", check_real(level, name, "level"))
        self.declare_input("u", 1)
        self.declare_discrete_state([0.0])
        self.declare_output("count", lambda t, x, u, p: x.discrete, depends_on=())
        self.declare_witness(
            "crossing", lambda t, x, u, p: u[0] - p["level"], direction, update=lambda t, x, u, p: x.discrete + 1
        )
