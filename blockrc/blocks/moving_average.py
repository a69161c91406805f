"""Exact moving average over a sliding window."""

from __future__ import annotations

from typing import Any, Callable, Optional, Sequence

import numpy as np
from scipy.integrate import quad_vec

from ..errors import ParameterError
from ..framework.block import LeafBlock
from ..framework.ports import PerSecond, SameAs
from ..framework.checks import check_flag, check_history, check_int, check_real


class MovingAverage(LeafBlock):
    """Exact moving average ``M(s) = (1 - e^{-sT}) / (T s)`` of a continuous signal.

    Ports
    -----
    u : input, width w
    y : output, width w (no direct feedthrough)
    dy : output, width w, only with ``derivative_output=True``: the exact time
        derivative of y (direct feedthrough from u)

    Equations
    ---------
    y(t) = (1/T) integral_{t-T}^{t} u(s) ds, computed as the state of
    ``y' = (u(t) - u(t - T)) / T`` with ``y(t0) = (1/T) integral_{-T}^{0} h(s) ds``
    for the initial history ``h`` (zero by default, so ``y(t0) = 0``);
    ``dy = (u(t) - u(t - T)) / T``, no numerical differentiation.

    Timing: continuous; ``u(t - T)`` is a delayed read (see
    :class:`~blockrc.blocks.transport_delay.TransportDelay`), so the scheduler
    breaks the integration at every kink of ``u`` plus ``T``.

    Parameters
    ----------
    name : str
        Block name.
    window_s : float
        The window T [s], > 0.
    width : int
        Signal width. Default 1.
    initial_history : callable, optional
        ``h(t)``: the input for ``t`` before the start (scalar or width w).
        Default: zero. The initial state is its mean over ``[-T, 0]``, by
        adaptive Gauss-Kronrod quadrature split at the breakpoints.
    history_breakpoints : sequence of float
        Instants in ``(-T, 0)`` where ``h`` is not smooth.
    derivative_output : bool
        Also provide the output ``dy``. Default False.

    Examples
    --------
    >>> ma = MovingAverage("ma", 0.5, initial_history=lambda t: 2.0)
    >>> ma.initial_continuous_state
    array([2.])
    """

    def __init__(
        self,
        name: str,
        window_s: float,
        *,
        width: int = 1,
        initial_history: Optional[Callable[[float], Any]] = None,
        history_breakpoints: Sequence[float] = (),
        derivative_output: bool = False,
    ) -> None:
        super().__init__(name)
        T = check_real(window_s, name, "window_s", positive=True)
        w = check_int(width, name, "width", 1)
        history, breakpoints = check_history(initial_history, history_breakpoints, name)
        self.window_s = T
        self.declare_input("u", w)
        self.declare_delayed_input("u", T, history, breakpoints)
        x0 = np.zeros(w) if history is None else self._history_mean(history, T, w, breakpoints, name)
        self.declare_continuous_state(x0, lambda t, x, u, p: (u[0] - u[1]) / T)
        self.declare_output("y", lambda t, x, u, p: x.continuous, width=w, depends_on=(), unit=SameAs("u"))
        if check_flag(derivative_output, name, "derivative_output"):
            self.declare_output("dy", lambda t, x, u, p: (u[0] - u[1]) / T, width=w, depends_on=("u", "u@window"),
                               unit=PerSecond("u"))

    @staticmethod
    def _history_mean(
        history: Callable[[float], Any], T: float, w: int, breakpoints: tuple[float, ...], block: str
    ) -> np.ndarray:
        """``(1/T) integral_{-T}^{0} h``, split at the breakpoints inside the window."""

        def h(s: float) -> np.ndarray:
            value = np.asarray(history(s), dtype=float).reshape(-1)
            if value.size == 1:
                return np.full(w, value[0])
            if value.size != w:
                raise ParameterError(
                    "initial_history returns the wrong number of values", block=block,
                    parameter="initial_history", expected=f"1 or {w} values", found=f"{value.size} values at t={s!r}",
                )
            return value

        inside = [b for b in breakpoints if -T < b < 0]
        try:
            integral, _ = quad_vec(h, -T, 0.0, epsabs=1e-15, epsrel=1e-14, points=inside or None, limit=2000)
        except ParameterError:
            raise
        except Exception as exc:  # noqa: BLE001 - a failing user function is reported with the block
            raise ParameterError(
                "initial_history could not be evaluated", block=block, parameter="initial_history",
                found=f"{type(exc).__name__}: {exc}",
            ) from exc
        return np.asarray(integral, dtype=float).reshape(-1) / T
