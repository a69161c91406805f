"""Periodic sequence source."""

from __future__ import annotations

import numbers
from typing import Any, Optional

import casadi as ca

from ..errors import ParameterError
from ..framework.block import LeafBlock
from ..framework.sample_time import TimeLike
from ..framework.checks import check_flag, check_int, real_array


class SequenceSource(LeafBlock):
    """Discrete source that plays a sequence of vectors, cyclically or once.

    Ports
    -----
    y : output, width m (rows of ``values``)

    Equations
    ---------
    y_k = values[:, (k + shift) mod N] (cyclic) or values[:, min(k + shift, N - 1)],
    at t_k = offset + k period; the counter k is the block's discrete state.

    Timing: periodic(period, offset).

    Parameters
    ----------
    name : str
        Block name.
    values : array_like
        Shape (m, N): N vectors of width m (a 1-D array is one signal, m = 1).
    period_s, offset_s : float
        Sample period and offset [s].
    shift : int
        The first hit plays column ``shift`` (mod N when cyclic; ``>= 0``
        otherwise, a shift of N or more plays the last column). Default 0.
    cyclic : bool
        Repeat the sequence (default) or hold its last value.
    unit : str, optional
        Unit of the values (e.g. ``"rad"``), for plots and exports.
    """

    def __init__(
        self, name: str, values: Any, period_s: TimeLike, offset_s: TimeLike = 0, *, shift: int = 0, cyclic: bool = True,
        unit: Optional[str] = None,
    ) -> None:
        super().__init__(name)
        v = real_array(values, name, "values")
        if v.ndim == 1:
            v = v[None, :]
        if v.ndim != 2 or v.shape[1] == 0:
            raise ParameterError(
                "values must have shape (width, N)", block=name, parameter="values",
                expected="a non-empty 1-D sequence or 2-D array", found=f"shape {v.shape}",
            )
        n = v.shape[1]
        cyclic = check_flag(cyclic, name, "cyclic")
        if cyclic and isinstance(shift, numbers.Integral) and not isinstance(shift, bool):
            shift = int(shift) % n
        else:  # non-integers are refused, and a one-shot sequence cannot start before its first value
            shift = check_int(shift, name, "shift", 0)
        self.declare_parameter("values", v)
        self.declare_discrete_state([float(shift)])
        self.declare_periodic_update(period_s, offset_s, self._next(n, cyclic))
        self.declare_output("y", self._play(n), width=v.shape[0], depends_on=(), unit=unit)

    @staticmethod
    def _next(n: int, cyclic: bool) -> Any:
        def update(t: Any, x: Any, u: Any, p: Any) -> Any:
            k = x.discrete[0] + 1
            return ca.if_else(k >= n, k - n, k) if cyclic else ca.fmin(k, n - 1)

        return update

    @staticmethod
    def _play(n: int) -> Any:
        def output(t: Any, x: Any, u: Any, p: Any) -> Any:
            k = x.discrete[0]
            y = p["values"][:, 0]
            for j in range(1, n):  # select column k without indexing by a symbol
                y = ca.if_else(k >= j - 0.5, p["values"][:, j], y)
            return y

        return output
