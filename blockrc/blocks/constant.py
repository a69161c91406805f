"""Constant source."""

from __future__ import annotations

from typing import Any, Optional

from ..framework.block import LeafBlock
from ..framework.sample_time import ConstantSampleTime
from ..framework.checks import real_vector


class Constant(LeafBlock):
    """Constant source.

    Ports
    -----
    y : output, width ``len(value)``

    Equations
    ---------
    y(t) = value (a tunable parameter)

    Timing: constant.

    Parameters
    ----------
    name : str
        Block name.
    value : float or array_like
        The output value (finite scalar or non-empty vector).
    unit : str, optional
        Unit of the value (e.g. ``"rad"``), for plots and exports.
    """

    def __init__(self, name: str, value: Any, unit: Optional[str] = None) -> None:
        super().__init__(name)
        v = real_vector(value, name, "value")
        self.declare_parameter("value", v)
        self.declare_output("y", lambda t, x, u, p: p["value"], width=v.size, depends_on=(), unit=unit)
        self.declare_sample_time(ConstantSampleTime())
