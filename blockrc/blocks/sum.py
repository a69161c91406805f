"""Sum of signals with signs."""

from __future__ import annotations

from typing import Any, Optional, Sequence, Union

from ..framework.block import LeafBlock
from ..framework.ports import AnyInput, SameAs
from ..framework.checks import check_optional_width, check_same_widths, check_signs


class Sum(LeafBlock):
    """Elementwise sum of inputs, each added or subtracted.

    Ports
    -----
    u0, u1, ... : inputs, one per sign, all of the same width n (inferred)
    y : output, width n

    Equations
    ---------
    y = s_0 u0 + s_1 u1 + ...,  s_i = +1 for "+", -1 for "-"

    Timing: inherited.

    Parameters
    ----------
    name : str
        Block name.
    signs : str or sequence of str
        One ``"+"`` or ``"-"`` per input, e.g. ``"+-"`` or ``["+", "-"]``.
    width : int, optional
        Width of every input (default: inferred from the sources; all inputs must
        then have the same width, checked when the diagram is simulated).

    Examples
    --------
    >>> Sum("e", "+-").input_names
    ('u0', 'u1')
    """

    def __init__(self, name: str, signs: Union[str, Sequence[str]] = "++", width: Optional[int] = None) -> None:
        super().__init__(name)
        self.signs = check_signs(signs, name, "signs", "+-")
        width = check_optional_width(width, name)
        names = [f"u{i}" for i in range(len(self.signs))]
        for port in names:
            self.declare_input(port, width)
        signs_ = self.signs

        def output(t: Any, x: Any, u: Any, p: Any) -> Any:
            check_same_widths(u, name, names)
            total = u[0] if signs_[0] == "+" else -u[0]
            for sign, value in zip(signs_[1:], u[1:]):
                total = total + value if sign == "+" else total - value
            return total

        self.declare_output("y", output, width=SameAs("u0"), unit=AnyInput())
