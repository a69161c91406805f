"""Saturation: clip a signal to bounds."""

from __future__ import annotations

from typing import Any, Optional

import casadi as ca
import numpy as np

from ..errors import ParameterError
from ..framework.block import LeafBlock
from ..framework.ports import SameAs
from ..framework.checks import broadcast_vectors, check_flag, check_optional_width, real_vector


class Saturation(LeafBlock):
    """Clips each element of the input to ``[lower, upper]``.

    Ports
    -----
    u : input, width n (inferred for scalar bounds, else the bounds' length)
    y : output, width n

    Equations
    ---------
    y = min(max(u, lower), upper)  elementwise

    Timing: inherited. With ``zero_crossings`` (the default) the block declares
    the witnesses ``upper`` (``u - upper``) and ``lower`` (``u - lower``), both
    directions, one per element: integration intervals end at the corners, so the
    solver never steps over a kink.

    Parameters
    ----------
    name : str
        Block name.
    lower, upper : float or array_like
        Bounds (tunable; ``-inf`` / ``inf`` for no bound), ``lower <= upper``.
        Defaults -1 and 1.
    width : int, optional
        Signal width (default: the bounds' length if they are vectors, else
        inferred).
    zero_crossings : bool
        Locate the corners (default True).

    Examples
    --------
    >>> Saturation("sat", -2.0, [1.0, 3.0]).inputs[0].width
    2
    """

    def __init__(
        self, name: str, lower: Any = -1.0, upper: Any = 1.0, width: Optional[int] = None, zero_crossings: bool = True
    ) -> None:
        super().__init__(name)
        width = check_optional_width(width, name)
        bounds = {
            "lower": real_vector(lower, name, "lower", finite=False),
            "upper": real_vector(upper, name, "upper", finite=False),
        }
        if any(np.isnan(v).any() for v in bounds.values()):
            raise ParameterError("bounds must not be NaN", block=name, parameter="lower, upper", found=bounds)
        vector = any(v.size > 1 for v in bounds.values()) or width is not None
        n = broadcast_vectors(bounds, name, width)
        lo, hi = np.broadcast_arrays(bounds["lower"], bounds["upper"])
        if np.any(lo > hi):
            raise ParameterError(
                "lower bound above upper bound", block=name, parameter="lower, upper",
                expected="lower <= upper", found=f"lower={bounds['lower'].tolist()}, upper={bounds['upper'].tolist()}",
            )
        if vector:
            self.declare_input("u", n)
            for key, value in bounds.items():
                self.declare_parameter(key, value if value.size == n else value.repeat(n))
            self.declare_output("y", lambda t, x, u, p: ca.fmin(ca.fmax(u[0], p["lower"]), p["upper"]), width=n)
        else:
            self.declare_input("u", None)
            self.declare_parameter("lower", bounds["lower"][0])
            self.declare_parameter("upper", bounds["upper"][0])
            self.declare_output(
                "y", lambda t, x, u, p: ca.fmin(ca.fmax(u[0], p["lower"]), p["upper"]), width=SameAs("u")
            )
        if check_flag(zero_crossings, name, 'zero_crossings'):
            w = n if vector else SameAs("u")
            self.declare_witness("upper", lambda t, x, u, p: corner(u[0], p["upper"]), "both", width=w)
            self.declare_witness("lower", lambda t, x, u, p: corner(u[0], p["lower"]), "both", width=w)


def corner(u: Any, bound: Any) -> Any:
    """``u - bound``, or a constant 1 where the bound is infinite (no corner)."""
    return ca.if_else(ca.fabs(bound) == ca.inf, 1.0, u - bound) if not isinstance(bound, np.ndarray) else u - bound
