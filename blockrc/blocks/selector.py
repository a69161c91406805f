"""Selector: pick elements of a vector."""

from __future__ import annotations

import numbers
from typing import Any, Optional, Sequence, Union

import casadi as ca

from ..errors import ParameterError, ShapeMismatchError
from ..framework.block import LeafBlock
from ..framework.checks import check_optional_width


class Selector(LeafBlock):
    """Picks elements of the input vector, in any order, repeats allowed.

    Ports
    -----
    u : input, width n (inferred unless given)
    y : output, width ``len(indices)``

    Equations
    ---------
    y_j = u[indices[j]]  (0-based)

    Timing: inherited.

    Parameters
    ----------
    name : str
        Block name.
    indices : int or sequence of int
        0-based indices into the input, each ``>= 0`` (and ``< width``).
    width : int, optional
        Input width (default: inferred; the indices are then checked when the
        diagram is simulated).

    Examples
    --------
    >>> Selector("sel", [2, 0], width=3).outputs[0].width
    2
    """

    def __init__(self, name: str, indices: Union[int, Sequence[int]], width: Optional[int] = None) -> None:
        super().__init__(name)
        width = check_optional_width(width, name)
        try:
            items = [indices] if isinstance(indices, (int, numbers.Integral)) else list(indices)
        except TypeError as exc:
            raise ParameterError(
                "indices must be an int or a list of ints", block=name, parameter="indices",
                expected="ints >= 0 (0-based)", found=repr(indices)[:80],
            ) from exc
        if not items or any(isinstance(i, bool) or not isinstance(i, numbers.Integral) or i < 0 for i in items):
            raise ParameterError(
                "indices must be a non-empty list of non-negative integers", block=name, parameter="indices",
                expected="ints >= 0 (0-based)", found=repr(indices),
            )
        self.indices = tuple(int(i) for i in items)
        if width is not None and max(self.indices) >= width:
            raise ParameterError(
                "index out of range", block=name, parameter="indices",
                expected=f"indices < width = {width}", found=list(self.indices),
            )
        self.declare_input("u", width)
        picks = list(self.indices)

        def output(t: Any, x: Any, u: Any, p: Any) -> Any:
            n = u[0].shape[0]
            if max(picks) >= n:
                raise ShapeMismatchError(
                    "index out of range for the input width", block=name, port="u",
                    expected=f"indices < {n}", found=picks,
                )
            return ca.vertcat(*[u[0][i] for i in picks])

        self.declare_output("y", output, width=len(picks))
