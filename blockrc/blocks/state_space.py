"""Continuous-time linear state-space system."""

from __future__ import annotations

from typing import Any, Optional

import casadi as ca

from ..errors import ParameterError
from ..framework.block import LeafBlock
from ..framework.sample_time import Inherited
from ._lti import (
    control_state_space,
    has_feedthrough,
    initial_state,
    is_control_system,
    require_continuous,
    state_space_matrices,
)


class StateSpace(LeafBlock):
    """Continuous-time linear system ``x' = A x + B u``, ``y = C x + D u``.

    Ports
    -----
    u : input, width m (columns of B)
    y : output, width p (rows of C); direct feedthrough only if D != 0

    Equations
    ---------
    x' = A x + B u,  y = C x + D u,  x(0) = x0

    Timing: continuous (inherited when there are no states: ``y = D u``).

    Parameters
    ----------
    name : str
        Block name.
    A : array_like (n, n) or control.StateSpace
        State matrix, or a continuous python-control system (``dt == 0``; then
        B, C and D must be left out).
    B, C, D : array_like, optional
        Input (n, m), output (p, n) and feedthrough (p, m) matrices. A 1-D ``B``
        is a column, a 1-D ``C`` a row; ``D`` defaults to zero, a scalar ``D`` is
        broadcast.
    x0 : float or array_like, optional
        Initial state (a scalar is broadcast). Default 0.

    Notes
    -----
    A, B, C and D are tunable parameters. Whether the output feeds ``u``
    through is fixed at construction from ``D != 0``; a zero D is not declared,
    so it cannot be tuned away from zero.

    Examples
    --------
    >>> sys = StateSpace("plant", [[0, 1], [-4, -0.4]], [0, 4], [1, 0])
    >>> sys.outputs[0].depends_on
    ()
    """

    def __init__(
        self, name: str, A: Any, B: Any = None, C: Any = None, D: Any = None, *, x0: Optional[Any] = None
    ) -> None:
        super().__init__(name)
        if is_control_system(A, "StateSpace"):
            if B is not None or C is not None or D is not None:
                raise ParameterError(
                    "give either a control.StateSpace or the matrices A, B, C, D", block=name,
                    parameter="B, C, D", expected="None with a control.StateSpace", found="matrices as well",
                )
            (a, b, c, d), dt = control_state_space(A, name)
            require_continuous(dt, name, "use DiscreteStateSpace for a discrete-time system")
        else:
            if B is None or C is None:
                raise ParameterError(
                    "B and C are required", block=name, parameter="B, C", expected="matrices", found=(B, C)
                )
            a, b, c, d = state_space_matrices(A, B, C, D, name)
        n, m, p = a.shape[0], b.shape[1], c.shape[0]
        feedthrough = has_feedthrough(d)
        self.declare_input("u", m)
        if n == 0:
            self.declare_parameter("D", d)
            self.declare_output("y", lambda t, x, u, p_: ca.mtimes(p_["D"], u[0]), width=p)
            self.declare_sample_time(Inherited())
            return
        for key, value in (("A", a), ("B", b), ("C", c)):
            self.declare_parameter(key, value)
        self.declare_continuous_state(
            initial_state(x0, n, name),
            lambda t, x, u, p_: ca.mtimes(p_["A"], x.continuous) + ca.mtimes(p_["B"], u[0]),
        )
        if feedthrough:
            self.declare_parameter("D", d)
            self.declare_output(
                "y", lambda t, x, u, p_: ca.mtimes(p_["C"], x.continuous) + ca.mtimes(p_["D"], u[0]), width=p
            )
        else:
            self.declare_output("y", lambda t, x, u, p_: ca.mtimes(p_["C"], x.continuous), width=p, depends_on=())
