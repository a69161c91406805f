"""Integrator."""

from __future__ import annotations

from typing import Any, Optional

from ..framework.block import LeafBlock
from ._checks import real_vector


class Integrator(LeafBlock):
    """Continuous integrator.

    Ports
    -----
    u : input, width n
    y : output, width n (no feedthrough)

    Equations
    ---------
    x' = u,  y = x,  x(0) = x0

    Timing: continuous.

    Parameters
    ----------
    name : str
        Block name.
    x0 : float or array_like
        Initial state (finite); its length sets the width. Default 0.
    unit : str, optional
        Unit of the output (the input's unit times seconds), for plots and exports.
    """

    def __init__(self, name: str, x0: Any = 0.0, unit: Optional[str] = None) -> None:
        super().__init__(name)
        x0 = real_vector(x0, name, "x0")
        self.declare_input("u", x0.size)
        self.declare_continuous_state(x0, lambda t, x, u, p: u[0])
        self.declare_output("y", lambda t, x, u, p: x.continuous, width=x0.size, depends_on=(), unit=unit)
