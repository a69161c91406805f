"""Dead zone."""

from __future__ import annotations

from typing import Any

import casadi as ca

from ..errors import ParameterError
from ..framework.block import LeafBlock
from ..framework.ports import SameAs
from ..framework.checks import check_real


class DeadZone(LeafBlock):
    """Zero output inside ``[lower, upper]``, the input's excess outside.

    Ports
    -----
    u : input, width n (inferred)
    y : output, width n

    Equations
    ---------
    y = u - upper  for u > upper;   y = 0  for lower <= u <= upper;
    y = u - lower  for u < lower    (elementwise)

    Timing: inherited, with the witnesses ``upper`` and ``lower`` (both
    directions, one per element): integration intervals end at the corners.

    Parameters
    ----------
    name : str
        Block name.
    lower, upper : float
        The zone, ``lower <= upper`` (tunable). Defaults -0.5 and 0.5.

    Examples
    --------
    >>> [w.name for w in DeadZone("dz").witnesses]
    ['upper', 'lower']
    """

    def __init__(self, name: str, lower: float = -0.5, upper: float = 0.5) -> None:
        super().__init__(name)
        lo, hi = check_real(lower, name, "lower"), check_real(upper, name, "upper")
        if lo > hi:
            raise ParameterError("lower above upper", block=name, parameter="lower", expected=f"<= upper = {hi}", found=lo)
        self.declare_parameter("lower", lo)
        self.declare_parameter("upper", hi)
        self.declare_input("u", None)

        def out(t: Any, x: Any, u: Any, p: Any) -> Any:
            v = u[0]
            return ca.if_else(v > p["upper"], v - p["upper"], ca.if_else(v < p["lower"], v - p["lower"], 0 * v))

        self.declare_output("y", out, width=SameAs("u"))
        self.declare_witness("upper", lambda t, x, u, p: u[0] - p["upper"], "both", width=SameAs("u"))
        self.declare_witness("lower", lambda t, x, u, p: u[0] - p["lower"], "both", width=SameAs("u"))
