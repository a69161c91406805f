"""Mux: concatenate signals into one vector."""

from __future__ import annotations

from typing import Sequence, Union

import casadi as ca

from ..framework.block import LeafBlock
from ..framework.checks import port_widths


class Mux(LeafBlock):
    """Concatenates its inputs into one vector.

    Ports
    -----
    u0, u1, ... : inputs of the given widths
    y : output, width ``sum(widths)``

    Equations
    ---------
    y = [u0; u1; ...]

    Timing: inherited.

    Parameters
    ----------
    name : str
        Block name.
    widths : int or sequence of int
        The width of each input, or the number of scalar inputs.

    Examples
    --------
    >>> Mux("m", [2, 1]).outputs[0].width
    3
    """

    def __init__(self, name: str, widths: Union[int, Sequence[int]]) -> None:
        super().__init__(name)
        self.widths = tuple(port_widths(widths, name))
        for i, w in enumerate(self.widths):
            self.declare_input(f"u{i}", w)
        self.declare_output("y", lambda t, x, u, p: ca.vertcat(*u), width=sum(self.widths))
