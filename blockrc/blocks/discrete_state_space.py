"""Discrete-time linear state-space system."""

from __future__ import annotations

from typing import Any, Optional

import casadi as ca

from ..errors import ParameterError
from ..framework.block import LeafBlock
from ..framework.sample_time import TimeLike
from ._lti import (
    control_state_space,
    discrete_period,
    has_feedthrough,
    initial_state,
    is_control_system,
    state_space_matrices,
)


class DiscreteStateSpace(LeafBlock):
    """Discrete-time linear system ``x_{k+1} = A x_k + B u_k``, ``y_k = C x_k + D u_k``.

    Ports
    -----
    u : input, width m (columns of B)
    y : output, width p (rows of C); direct feedthrough only if D != 0

    Equations
    ---------
    y_k = C x_k + D u_k,  x_{k+1} = A x_k + B u_k,  x_0 = x0

    Timing: periodic(period, offset). At the hit t_k the output is computed from
    x_k and u(t_k), then the state is updated; the output is held until t_{k+1}.

    Parameters
    ----------
    name : str
        Block name.
    A : array_like (n, n) or control.StateSpace
        State matrix, or a discrete python-control system (``dt > 0``, or
        ``dt=True`` together with ``period_s``; then B, C, D must be left out).
    B, C, D : array_like, optional
        Input (n, m), output (p, n) and feedthrough (p, m) matrices. A 1-D ``B``
        is a column, a 1-D ``C`` a row; ``D`` defaults to zero.
    period_s : float, optional
        Sample period [s]. Default: the system's ``dt``; if both are given
        they must agree. Required for plain matrices.
    offset_s : float
        First hit [s]. Default 0.
    x0 : float or array_like, optional
        Initial state x_0 (a scalar is broadcast). Default 0.

    Notes
    -----
    A, B, C and D are tunable parameters; feedthrough is fixed at construction
    from ``D != 0`` (a zero D is not declared, so it cannot be tuned away from
    zero).

    Examples
    --------
    >>> acc = DiscreteStateSpace("acc", 1.0, 0.1, 1.0, period_s=0.1)
    >>> str(acc.sample_time)
    'periodic(1/10)'
    """

    def __init__(
        self,
        name: str,
        A: Any,
        B: Any = None,
        C: Any = None,
        D: Any = None,
        *,
        period_s: Optional[TimeLike] = None,
        offset_s: TimeLike = 0,
        x0: Optional[Any] = None,
    ) -> None:
        super().__init__(name)
        hint = "use StateSpace for a continuous system, or discretise it with control.c2d"
        if is_control_system(A, "StateSpace"):
            if B is not None or C is not None or D is not None:
                raise ParameterError(
                    "give either a control.StateSpace or the matrices A, B, C, D", block=name,
                    parameter="B, C, D", expected="None with a control.StateSpace", found="matrices as well",
                )
            (a, b, c, d), dt = control_state_space(A, name)
            period = discrete_period(dt, period_s, name, hint)
        else:
            if B is None or C is None:
                raise ParameterError(
                    "B and C are required", block=name, parameter="B, C", expected="matrices", found=(B, C)
                )
            a, b, c, d = state_space_matrices(A, B, C, D, name)
            period = discrete_period(None, period_s, name, hint)
        n, m, p = a.shape[0], b.shape[1], c.shape[0]
        feedthrough = has_feedthrough(d) or n == 0
        self.declare_input("u", m)
        for key, value in (("A", a), ("B", b), ("C", c)):
            if n:
                self.declare_parameter(key, value)
        if feedthrough:
            self.declare_parameter("D", d)
        self.declare_discrete_state(initial_state(x0, n, name))

        def update(t: Any, x: Any, u: Any, p_: Any) -> Any:
            return ca.mtimes(p_["A"], x.discrete) + ca.mtimes(p_["B"], u[0])

        self.declare_periodic_update(period, offset_s, update if n else None)
        if n == 0:
            self.declare_output("y", lambda t, x, u, p_: ca.mtimes(p_["D"], u[0]), width=p)
        elif feedthrough:
            self.declare_output(
                "y", lambda t, x, u, p_: ca.mtimes(p_["C"], x.discrete) + ca.mtimes(p_["D"], u[0]), width=p
            )
        else:
            self.declare_output("y", lambda t, x, u, p_: ca.mtimes(p_["C"], x.discrete), width=p, depends_on=())
