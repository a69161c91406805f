"""Elementwise product and quotient of signals."""

from __future__ import annotations

from typing import Any, Optional, Sequence, Union

from ..framework.block import LeafBlock
from ..framework.ports import SameAs
from ..framework.checks import check_optional_width, check_same_widths, check_signs


class Product(LeafBlock):
    """Elementwise product of inputs, each multiplied or divided.

    Ports
    -----
    u0, u1, ... : inputs, one per operator, all of the same width n (inferred)
    y : output, width n

    Equations
    ---------
    y = u0^(e_0) * u1^(e_1) * ...  elementwise,  e_i = +1 for "*", -1 for "/"
    (a leading "/" gives ``1 / u0``)

    Timing: inherited. A division by zero raises a NonFiniteValueError naming
    the block at the time it happens.

    Parameters
    ----------
    name : str
        Block name.
    ops : str or sequence of str
        One ``"*"`` or ``"/"`` per input, e.g. ``"**/"``.
    width : int, optional
        Width of every input (default: inferred from the sources; all inputs must
        have the same width).

    Examples
    --------
    >>> Product("ratio", "*/").input_names
    ('u0', 'u1')
    """

    def __init__(self, name: str, ops: Union[str, Sequence[str]] = "**", width: Optional[int] = None) -> None:
        super().__init__(name)
        self.ops = check_signs(ops, name, "ops", "*/")
        width = check_optional_width(width, name)
        names = [f"u{i}" for i in range(len(self.ops))]
        for port in names:
            self.declare_input(port, width)
        ops_ = self.ops

        def output(t: Any, x: Any, u: Any, p: Any) -> Any:
            check_same_widths(u, name, names)
            result = u[0] if ops_[0] == "*" else 1.0 / u[0]
            for op, value in zip(ops_[1:], u[1:]):
                result = result * value if op == "*" else result / value
            return result

        self.declare_output("y", output, width=SameAs("u0"))
