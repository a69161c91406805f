"""Gain: scalar or matrix."""

from __future__ import annotations

from typing import Any, Optional

import casadi as ca

from ..errors import ParameterError
from ..framework.block import LeafBlock
from ..framework.ports import SameAs
from ..framework.checks import check_optional_width, real_array


class Gain(LeafBlock):
    """Static gain, scalar (elementwise) or matrix.

    Ports
    -----
    u : input, width n (inferred for a scalar gain, len(K) for a vector gain,
        columns of K for a matrix gain)
    y : output, width n (scalar or vector gain) or rows of K (matrix gain)

    Equations
    ---------
    y = K u (matrix gain),  y_i = K u_i or y_i = K_i u_i (scalar or vector gain,
    elementwise)

    Timing: inherited.

    Parameters
    ----------
    name : str
        Block name.
    gain : float or array_like
        Scalar, vector (elementwise gains) or matrix (rows = output width,
        columns = input width); tunable parameter ``K``, finite.
    width : int, optional
        Input width for a scalar gain (default: inferred from the source); for
        a vector or matrix gain it must equal the gain's length or columns.
    unit : str, optional
        Unit of the output (e.g. ``"N.m"`` for a gain in N.m/rad); default: the
        unit of the input (a gain without a unit scales, it does not convert).
    """

    def __init__(self, name: str, gain: Any, width: Optional[int] = None, unit: Optional[str] = None) -> None:
        super().__init__(name)
        k = real_array(gain, name, "gain")
        if k.size == 0:
            raise ParameterError("gain must not be empty", block=name, parameter="gain", found=f"shape {k.shape}")
        width = check_optional_width(width, name)
        out_unit = unit if unit is not None else SameAs("u")  # a gain without a unit keeps its input's
        columns = k.shape[1] if k.ndim == 2 else k.size
        if k.ndim in (1, 2) and width is not None and width != columns:
            raise ParameterError(
                "width does not match the gain", block=name, parameter="width",
                expected=f"{columns} (the gain's {'columns' if k.ndim == 2 else 'length'}) or None", found=width,
            )
        if k.ndim == 0:
            self.declare_input("u", width)
            self.declare_parameter("K", k)
            self.declare_output("y", lambda t, x, u, p: p["K"] * u[0], width=SameAs("u"), unit=out_unit)
        elif k.ndim == 2:
            self.declare_input("u", k.shape[1])
            self.declare_parameter("K", k)
            self.declare_output("y", lambda t, x, u, p: ca.mtimes(p["K"], u[0]), width=k.shape[0], unit=out_unit)
        elif k.ndim == 1:
            self.declare_input("u", k.size)
            self.declare_parameter("K", k)
            self.declare_output("y", lambda t, x, u, p: p["K"] * u[0], width=k.size, unit=out_unit)
        else:
            raise ParameterError(
                "gain must be a scalar, vector or matrix", block=name, parameter="gain", found=f"shape {k.shape}"
            )
