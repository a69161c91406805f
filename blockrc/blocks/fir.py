"""Finite impulse response filter."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..framework.block import LeafBlock
from ..framework.ports import SameAs
from ..framework.sample_time import TimeLike
from ..errors import ParameterError
from ..framework.checks import check_int, check_state_size, real_array, real_vector
from ._lti import shift_in


class FIR(LeafBlock):
    """Causal FIR filter ``y_k = sum_i h_i u_{k-i}``, elementwise on vectors.

    Ports
    -----
    u : input, width w
    y : output, width w; direct feedthrough only if h_0 != 0

    Equations
    ---------
    y_k = h_0 u_k + h_1 u_{k-1} + ... + h_n u_{k-n},  u_j = 0 for j < 0.
    The state is the FIFO of past inputs ``[u_{k-n}; ...; u_{k-1}]``, oldest
    first; the sum is accumulated from the oldest term, as
    ``scipy.signal.lfilter(h, [1], u)`` does.

    Timing: periodic(period, offset); the output is held between hits.

    Parameters
    ----------
    name : str
        Block name.
    coefficients : array_like
        ``h_0, ..., h_n`` (tunable parameter ``h``; ``h_0 == 0`` at
        construction means no feedthrough, and it must then stay zero).
    period_s, offset_s : float
        Sample period and offset [s].
    width : int
        Signal width; each element is filtered independently. Default 1.
    initial_inputs : array_like, optional
        The inputs before the first hit, ``[u_{-n}; ...; u_{-1}]`` oldest first,
        shape (n, w) or flat (n w): a filter that starts in a steady state.
        Default: zero.

    Examples
    --------
    >>> FIR("avg", [0.5, 0.5], 0.1).initial_discrete_state
    array([0.])
    """

    def __init__(
        self, name: str, coefficients: Any, period_s: TimeLike, offset_s: TimeLike = 0, width: int = 1,
        initial_inputs: Any = None,
    ) -> None:
        super().__init__(name)
        h = real_vector(coefficients, name, "coefficients")
        w = check_int(width, name, "width", 1)
        n = h.size - 1
        check_state_size(n * w, name, "coefficients, width")
        feedthrough = bool(h[0] != 0)
        self.declare_input("u", w)
        self.declare_parameter("h", h)
        if initial_inputs is None:
            past = np.zeros(n * w)
        else:
            past = real_array(initial_inputs, name, "initial_inputs").reshape(-1)
            if past.size != n * w:
                raise ParameterError(
                    "initial_inputs must hold the n past inputs of every element", block=name,
                    parameter="initial_inputs", expected=f"{n} x {w} = {n * w} values (n = len(h) - 1)",
                    found=f"{past.size} values",
                )
        self.declare_discrete_state(past)

        def output(t: Any, x: Any, u: Any, p: Any) -> Any:
            acc = None
            for i in range(n, 0, -1):  # oldest input u_{k-n} first
                term = p["h"][i] * x.discrete[(n - i) * w : (n - i + 1) * w]
                acc = term if acc is None else acc + term
            if feedthrough:
                acc = p["h"][0] * u[0] if acc is None else acc + p["h"][0] * u[0]
            return acc if acc is not None else np.zeros(w)

        def update(t: Any, x: Any, u: Any, p: Any) -> Any:
            return shift_in(x.discrete, u[0], w)

        self.declare_periodic_update(period_s, offset_s, update if n else None)
        self.declare_output("y", output, width=w, depends_on="all" if feedthrough else (), unit=SameAs("u"))
