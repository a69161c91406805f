"""Internal model of a periodic signal, the core of repetitive control."""

from __future__ import annotations

import numpy as np

from ..framework.block import LeafBlock
from ..framework.ports import SameAs
from ..framework.sample_time import TimeLike
from ..framework.checks import check_flag, check_int, check_state_size
from ._lti import shift_in


class InternalModel(LeafBlock):
    """Repetitive-control internal model ``1 / (1 - z^-N)`` (or ``z^-N / (1 - z^-N)``).

    Ports
    -----
    u : input, width w
    y : output, width w; direct feedthrough unless ``delayed``

    Equations
    ---------
    ``delayed=False``: y_k = u_k + y_{k-N}, i.e. ``Y(z) = U(z) / (1 - z^-N)``.
    ``delayed=True``:  y_k = u_{k-N} + y_{k-N}, i.e. ``Y(z) = z^-N U(z) / (1 - z^-N)``.
    Zero initial conditions (u_j = y_j = 0 for j < 0). The state is a FIFO of N
    slots, oldest first: the past outputs ``y_{k-N}, ..., y_{k-1}``, or for the
    delayed model ``v_{k-N}, ..., v_{k-1}`` with ``v_k = u_k + v_{k-N}`` and
    ``y_k = v_{k-N}``.

    Timing: periodic(period, offset); the output is held between hits. With
    ``N`` samples per period of the reference, the model has poles at every
    harmonic of the period ``N * period_s``.

    Parameters
    ----------
    name : str
        Block name.
    N : int
        Length of the period in samples, >= 1.
    period_s, offset_s : float
        Sample period and offset [s].
    delayed : bool
        Use the strictly causal form ``z^-N / (1 - z^-N)`` (no feedthrough).
        Default False.
    width : int
        Signal width; each element has its own model. Default 1.

    Examples
    --------
    >>> im = InternalModel("im", 4, 0.001, delayed=True)
    >>> im.outputs[0].depends_on, im.initial_discrete_state.size
    ((), 4)
    """

    def __init__(
        self, name: str, N: int, period_s: TimeLike, offset_s: TimeLike = 0, *, delayed: bool = False, width: int = 1
    ) -> None:
        super().__init__(name)
        n = check_int(N, name, "N", 1)
        w = check_int(width, name, "width", 1)
        check_state_size(n * w, name, "N, width")
        self.N = n
        self.delayed = check_flag(delayed, name, "delayed")
        self.declare_input("u", w)
        self.declare_discrete_state(np.zeros(n * w))
        # Both forms push u_k + (oldest slot): y_k for the plain model, v_k for the delayed one.
        self.declare_periodic_update(
            period_s, offset_s, lambda t, x, u, p: shift_in(x.discrete, u[0] + x.discrete[0:w], w)
        )
        if self.delayed:
            self.declare_output("y", lambda t, x, u, p: x.discrete[0:w], width=w, depends_on=(), unit=SameAs("u"))
        else:
            self.declare_output("y", lambda t, x, u, p: u[0] + x.discrete[0:w], width=w, unit=SameAs("u"))
