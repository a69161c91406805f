"""Gain: scalar or matrix."""

from __future__ import annotations

from typing import Any, Optional

import casadi as ca
import numpy as np

from ..errors import ParameterError
from ..framework.block import LeafBlock
from ..framework.ports import SameAs


class Gain(LeafBlock):
    """Static gain, scalar (elementwise) or matrix.

    Ports
    -----
    u : input, width n (inferred for a scalar gain)
    y : output, width n (scalar gain) or rows of K (matrix gain)

    Equations
    ---------
    y = K u

    Timing: inherited.

    Parameters
    ----------
    name : str
        Block name.
    gain : float or array_like
        Scalar, or a matrix (rows = output width, columns = input width).
    width : int, optional
        Input width for a scalar gain (default: inferred from the source).
    """

    def __init__(self, name: str, gain: Any, width: Optional[int] = None) -> None:
        super().__init__(name)
        k = np.array(gain, dtype=float)
        if k.ndim == 0:
            self.declare_input("u", width)
            self.declare_parameter("K", k)
            self.declare_output("y", lambda t, x, u, p: p["K"] * u[0], width=SameAs("u"))
        elif k.ndim == 2:
            self.declare_input("u", k.shape[1])
            self.declare_parameter("K", k)
            self.declare_output("y", lambda t, x, u, p: ca.mtimes(p["K"], u[0]), width=k.shape[0])
        elif k.ndim == 1:
            self.declare_input("u", k.size)
            self.declare_parameter("K", k)
            self.declare_output("y", lambda t, x, u, p: p["K"] * u[0], width=k.size)
        else:
            raise ParameterError("gain must be a scalar, vector or matrix", block=name, found=f"shape {k.shape}")
