"""Demux: split a vector into signals."""

from __future__ import annotations

from typing import Any, Sequence, Union

from ..framework.block import LeafBlock
from ..framework.checks import port_widths


class Demux(LeafBlock):
    """Splits its input vector into consecutive pieces.

    Ports
    -----
    u : input, width ``sum(widths)``
    y0, y1, ... : outputs of the given widths

    Equations
    ---------
    [y0; y1; ...] = u

    Timing: inherited.

    Parameters
    ----------
    name : str
        Block name.
    widths : int or sequence of int
        The width of each output, or the number of scalar outputs.

    Examples
    --------
    >>> Demux("d", [2, 1]).output_names
    ('y0', 'y1')
    """

    def __init__(self, name: str, widths: Union[int, Sequence[int]]) -> None:
        super().__init__(name)
        self.widths = tuple(port_widths(widths, name))
        self.declare_input("u", sum(self.widths))
        start = 0
        for i, w in enumerate(self.widths):
            self.declare_output(f"y{i}", self._piece(start, start + w), width=w)
            start += w

    @staticmethod
    def _piece(start: int, stop: int) -> Any:
        return lambda t, x, u, p: u[0][start:stop]
