"""Sign, with the solver landing on every zero crossing."""

from __future__ import annotations

import casadi as ca

from ..framework.block import LeafBlock
from ..framework.ports import SameAs


class Sign(LeafBlock):
    """Elementwise sign of the input.

    Ports
    -----
    u : input, width n (inferred)
    y : output, width n

    Equations
    ---------
    y = sign(u)  (1, 0 or -1 elementwise)

    Timing: inherited, with a witness ``u`` (both directions) per element: the
    scheduler ends integration intervals at every sign change, so the jump never
    falls inside a solver step. A loop that drives ``u`` back and forth across
    zero (sliding, chattering) ends in :class:`~blockrc.errors.ZenoError` at the
    time it starts, not in a hang.

    Parameters
    ----------
    name : str
        Block name.

    Examples
    --------
    >>> Sign("s").witnesses[0].name
    'zero'
    """

    def __init__(self, name: str) -> None:
        super().__init__(name)
        self.declare_input("u", None)
        self.declare_output("y", lambda t, x, u, p: ca.sign(u[0]), width=SameAs("u"))
        self.declare_witness("zero", lambda t, x, u, p: u[0], "both", width=SameAs("u"))
