"""Backward difference over a fixed lag."""

from __future__ import annotations

from typing import Any, Callable, Optional, Sequence

from ..framework.block import LeafBlock
from ..framework.ports import PerSecond, SameAs
from ..framework.sample_time import Continuous
from ..framework.checks import check_history, check_optional_width, check_real


class LagDifference(LeafBlock):
    """Backward difference quotient over a lag: the derivative of a moving average.

    Ports
    -----
    u : input, width n (inferred)
    y : output, width n

    Equations
    ---------
    y(t) = (u(t) - u(t - T)) / T,  i.e. Y(s) = (1 - e^{-sT}) / T U(s) = s M(s) U(s),

    which is exactly d/dt of the moving average M(s) = (1 - e^{-sT}) / (T s) of u
    (paper §2.1: the generator's derivatives are computed this way, with no
    numerical differentiation).

    Timing: continuous (reads its input's past through the delay history).

    Parameters
    ----------
    name : str
        Block name.
    lag_s : float
        The lag T > 0 [s].
    initial_history : callable, optional
        ``u(t)`` for t before the start (default 0).
    history_breakpoints : sequence of float
        Non-smooth instants of the initial history.
    width : int, optional
        Signal width (default: inferred).
    """

    def __init__(
        self,
        name: str,
        lag_s: float,
        initial_history: Optional[Callable[[float], Any]] = None,
        history_breakpoints: Sequence[float] = (),
        width: Optional[int] = None,
    ) -> None:
        super().__init__(name)
        lag = check_real(lag_s, name, "lag_s", positive=True)
        history, breakpoints = check_history(initial_history, history_breakpoints, name)
        self.declare_input("u", check_optional_width(width, name))
        self.declare_delayed_input("u", lag, history, breakpoints)
        self.lag_s = lag  # structural: it sets the delay the scheduler keeps history for
        self.declare_output("y", lambda t, x, u, p: (u[0] - u[1]) / lag, width=SameAs("u"), depends_on=("u",),
                           unit=PerSecond("u"))
        self.declare_sample_time(Continuous())
