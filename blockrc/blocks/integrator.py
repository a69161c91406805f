"""Integrator, optionally with limits (anti-windup) and an external reset."""

from __future__ import annotations

from typing import Any, Optional

import casadi as ca
import numpy as np

from ..errors import ParameterError
from ..framework.block import LeafBlock
from ..framework.events import Direction
from ..framework.checks import real_vector


class Integrator(LeafBlock):
    """Continuous integrator, with optional limits and reset.

    Ports
    -----
    u : input, width n
    reset : input, width 1 -- only with ``reset=...``
    y : output, width n (no feedthrough)

    Equations
    ---------
    x' = u,  y = x,  x(0) = x0.

    With limits, each element is held in ``[lower, upper]`` without windup: when
    ``x`` reaches ``upper`` (a located crossing of ``x - upper``) it is set to
    ``upper`` and stays there (``x' = min(u, 0)``) until ``u`` turns negative (a
    located crossing of ``u``); the same at ``lower``. The limit mode is the
    discrete state (``-1`` at lower, ``0`` free, ``1`` at upper).

    With a reset, ``x`` is set back to ``x0`` (tunable) whenever the ``reset``
    input crosses zero in the ``reset`` direction.

    Timing: continuous; limits and reset are state events (witnesses ``upper``,
    ``lower``, ``release_upper``, ``release_lower``, ``reset``).

    Parameters
    ----------
    name : str
        Block name.
    x0 : float or array_like
        Initial state (finite); its length sets the width. Default 0.
    lower, upper : float or array_like, optional
        Limits (tunable), ``lower < upper``; ``x0`` must lie between them.
    reset : {"rising", "falling", "both"}, optional
        Adds the ``reset`` input port and the direction of crossings that reset.
    unit : str, optional
        Unit of the output (the input's unit times seconds), for plots and exports.

    Examples
    --------
    >>> Integrator("i", 0.0, upper=1.0, reset="rising").input_names
    ('u', 'reset')
    """

    def __init__(
        self, name: str, x0: Any = 0.0, *, lower: Optional[Any] = None, upper: Optional[Any] = None,
        reset: Optional[str] = None, unit: Optional[str] = None,
    ) -> None:
        super().__init__(name)
        x0 = real_vector(x0, name, "x0")
        n = x0.size
        self.declare_input("u", n)
        limited = lower is not None or upper is not None
        if reset is not None and (not isinstance(reset, str) or reset not in ("rising", "falling", "both")):
            raise ParameterError("unknown reset direction", block=name, parameter="reset",
                                 expected="None, 'rising', 'falling' or 'both'", found=repr(reset)[:80])
        if reset is not None:
            self.declare_input("reset", 1)
            self.declare_parameter("x0", x0 if n > 1 else x0[0])
        if not limited:
            self.declare_continuous_state(x0, lambda t, x, u, p: u[0])
        else:
            lo = real_vector(-np.inf if lower is None else lower, name, "lower", finite=False)
            hi = real_vector(np.inf if upper is None else upper, name, "upper", finite=False)
            lo, hi = (np.broadcast_to(v, (n,)).astype(float) if v.size in (1, n) else v for v in (lo, hi))
            if lo.size != n or hi.size != n or np.any(lo >= hi) or np.any(x0 < lo) or np.any(x0 > hi):
                raise ParameterError(
                    "limits must satisfy lower < upper and contain x0", block=name, parameter="lower, upper",
                    expected=f"{n} values each, lower < upper, lower <= x0 <= upper",
                    found=f"lower={lo.tolist()}, upper={hi.tolist()}, x0={x0.tolist()}",
                )
            self.declare_parameter("lower", lo if n > 1 else lo[0])
            self.declare_parameter("upper", hi if n > 1 else hi[0])
            mode0 = np.where(x0 >= hi, 1.0, np.where(x0 <= lo, -1.0, 0.0))
            self.declare_discrete_state(mode0)
            self.declare_continuous_state(x0, _limited_derivative)
            self.declare_witness(
                "upper", lambda t, x, u, p: _finite_gap(x.continuous, p["upper"]), "rising", width=n,
                reset=lambda t, x, u, p: ca.if_else(x.fired > 0, p["upper"] + 0 * x.continuous, x.continuous),
                update=lambda t, x, u, p: ca.if_else(x.fired > 0, 1 + 0 * x.discrete, x.discrete),
            )
            self.declare_witness(
                "lower", lambda t, x, u, p: _finite_gap(x.continuous, p["lower"]), "falling", width=n,
                reset=lambda t, x, u, p: ca.if_else(x.fired > 0, p["lower"] + 0 * x.continuous, x.continuous),
                update=lambda t, x, u, p: ca.if_else(x.fired > 0, -1 + 0 * x.discrete, x.discrete),
            )
            self.declare_witness(
                "release_upper", lambda t, x, u, p: u[0], "falling", width=n,
                update=lambda t, x, u, p: ca.if_else((x.fired > 0) * (x.discrete > 0.5), 0 * x.discrete, x.discrete),
            )
            self.declare_witness(
                "release_lower", lambda t, x, u, p: u[0], "rising", width=n,
                update=lambda t, x, u, p: ca.if_else((x.fired > 0) * (x.discrete < -0.5), 0 * x.discrete, x.discrete),
            )
        if reset is not None:
            direction = Direction(reset)
            self.declare_witness(
                "reset", lambda t, x, u, p: u[1], direction,
                reset=lambda t, x, u, p: p["x0"] + 0 * x.continuous,
                update=(lambda t, x, u, p: ca.if_else(p["x0"] >= p["upper"], 1, ca.if_else(p["x0"] <= p["lower"], -1, 0))
                        + 0 * x.discrete) if limited else None,
            )
        self.declare_output("y", lambda t, x, u, p: x.continuous, width=n, depends_on=(), unit=unit)


def _limited_derivative(t: Any, x: Any, u: Any, p: Any) -> Any:
    mode, v = x.discrete, u[0]
    return ca.if_else(mode > 0.5, ca.fmin(v, 0), ca.if_else(mode < -0.5, ca.fmax(v, 0), v))


def _finite_gap(x: Any, bound: Any) -> Any:
    """``x - bound``, a constant where the bound is infinite (never crossed)."""
    return ca.if_else(ca.fabs(bound) == ca.inf, -ca.sign(bound) + 0 * x, x - bound)
