"""Delay by an integer number of sample periods."""

from __future__ import annotations

from typing import Any, Optional

from ..framework.block import LeafBlock
from ..framework.ports import SameAs
from ..framework.sample_time import TimeLike
from ..framework.checks import check_int, check_state_size, signal_width
from ._lti import shift_in


class Delay(LeafBlock):
    """Delays a sampled signal by ``n`` periods (z^-n).

    Ports
    -----
    u : input, width w
    y : output, width w (no direct feedthrough)

    Equations
    ---------
    y_k = u_{k-n},  with u_j = initial for j < 0. The state is the FIFO
    ``x_k = [u_{k-n}; ...; u_{k-1}]``, oldest first.

    Timing: periodic(period, offset); the output is held between hits.

    Parameters
    ----------
    name : str
        Block name.
    n : int
        Number of periods, >= 1.
    period_s, offset_s : float
        Sample period and offset [s].
    initial : float or array_like
        The input assumed before the first hit (its length sets the width).
        Default 0.
    width : int, optional
        Signal width, if ``initial`` is a scalar to broadcast.

    Examples
    --------
    >>> Delay("z3", 3, 0.1).initial_discrete_state
    array([0., 0., 0.])
    """

    def __init__(
        self,
        name: str,
        n: int,
        period_s: TimeLike,
        offset_s: TimeLike = 0,
        initial: Any = 0.0,
        width: Optional[int] = None,
    ) -> None:
        super().__init__(name)
        self.n = check_int(n, name, "n", 1)
        w, value = signal_width(initial, width, name)
        check_state_size(self.n * w, name, "n, width")
        self.declare_input("u", w)
        self.declare_discrete_state(value.reshape(1, -1).repeat(self.n, axis=0).reshape(-1))
        self.declare_periodic_update(period_s, offset_s, lambda t, x, u, p: shift_in(x.discrete, u[0], w))
        self.declare_output("y", lambda t, x, u, p: x.discrete[0:w], width=w, depends_on=(), unit=SameAs("u"))
