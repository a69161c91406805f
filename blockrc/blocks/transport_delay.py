"""Transport delay of a continuous signal."""

from __future__ import annotations

from typing import Any, Callable, Optional, Sequence

from ..framework.block import LeafBlock
from ..framework.ports import SameAs
from ..framework.sample_time import Continuous
from ..framework.checks import check_history, check_optional_width, check_real


class TransportDelay(LeafBlock):
    """Continuous transport delay ``y(t) = u(t - delay_s)``.

    Ports
    -----
    u : input, width n (inferred unless given)
    y : output, width n (no direct feedthrough: y reads only the past of u)

    Equations
    ---------
    y(t) = u(t - delay_s) for t - delay_s >= t0, else initial_history(t - delay_s)

    Timing: continuous. The past of ``u`` is the scheduler's Chebyshev history
    (a polynomial of degree ``nodes - 1`` per integration interval), so the
    delayed signal is exact for polynomial pieces and as accurate as the
    integration for smooth signals; the scheduler breaks intervals at every
    recorded breakpoint plus the delay, so kinks of u are reproduced exactly.

    Parameters
    ----------
    name : str
        Block name.
    delay_s : float
        The delay [s], > 0.
    initial_history : callable, optional
        ``h(t)``: the input for ``t`` before the start of the run (a scalar or
        an array of width n). Default: zero.
    history_breakpoints : sequence of float
        Instants before the start where ``h`` is not smooth.
    width : int, optional
        Signal width (default: inferred from the source).

    Examples
    --------
    >>> TransportDelay("dead", 0.25).delayed_inputs[0].delay_s
    0.25
    """

    def __init__(
        self,
        name: str,
        delay_s: float,
        *,
        initial_history: Optional[Callable[[float], Any]] = None,
        history_breakpoints: Sequence[float] = (),
        width: Optional[int] = None,
    ) -> None:
        super().__init__(name)
        delay = check_real(delay_s, name, "delay_s", positive=True)
        history, breakpoints = check_history(initial_history, history_breakpoints, name)
        self.declare_input("u", check_optional_width(width, name))
        self.declare_delayed_input("u", delay, history, breakpoints)
        self.declare_output("y", lambda t, x, u, p: u[1], width=SameAs("u"), depends_on=("u@delay",), unit=SameAs("u"))
        self.declare_sample_time(Continuous())
