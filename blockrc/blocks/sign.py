"""Sign, switching at located zero crossings."""

from __future__ import annotations

import casadi as ca

from ..framework.block import LeafBlock
from ..framework.checks import check_int


def declare_sign_mode(block: LeafBlock, width: int, witness: str) -> None:
    """The switching mode of a sign-like block, on input 0.

    Discrete state ``[m (width), started]``: at the run's first instant a time
    event sets ``m = sign(u)``; afterwards the rising / falling crossings of ``u``
    set ``m`` to +1 / -1 (where they fired).
    """
    block.declare_discrete_state([0.0] * (width + 1))

    def set_mode(value: float):  # noqa: ANN202
        def update(t: object, x: object, u: object, p: object) -> object:
            xd = x.discrete  # type: ignore[attr-defined]
            mode = ca.if_else(x.fired > 0, value + 0 * xd[:width], xd[:width])  # type: ignore[attr-defined]
            return ca.vertcat(mode, xd[width])

        return update

    block.declare_witness(f"{witness}_rising", lambda t, x, u, p: u[0], "rising", width=width, update=set_mode(1.0))
    block.declare_witness(f"{witness}_falling", lambda t, x, u, p: u[0], "falling", width=width, update=set_mode(-1.0))
    block.declare_time_event(
        "start", lambda t, x, p: ca.if_else(x.discrete[width] > 0.5, ca.inf, t),
        update=lambda t, x, u, p: ca.vertcat(ca.sign(u[0]), 1),
    )


def sign_of_mode(x: object, u: object, width: int) -> object:
    """The mode where it is set, else the input's sign (an input exactly 0 at the start)."""
    mode = x.discrete[:width]  # type: ignore[attr-defined]
    return ca.if_else(mode != 0, mode, ca.sign(u))


class Sign(LeafBlock):
    """Elementwise sign of the input, switching only at located zero crossings.

    Ports
    -----
    u : input, width ``width``
    y : output, width ``width``

    Equations
    ---------
    y = sign(u): ``y`` is the constant mode ``m`` -- the input's sign at the run's
    first instant, then +1 after a rising crossing and -1 after a falling one.

    Timing: inherited, with the witnesses ``zero_rising`` and ``zero_falling`` (u,
    one per element) and a time event ``start`` at the run's first instant. The solver never sees the jump inside a step. A loop that
    drives ``u`` back and forth across zero (sliding, chattering, ``x' = -sign(x)``)
    ends in :class:`~blockrc.errors.ZenoError` at the time it starts, not in a hang.

    Parameters
    ----------
    name : str
        Block name.
    width : int
        Signal width. Default 1.

    Examples
    --------
    >>> [w.name for w in Sign("s").witnesses]
    ['zero_rising', 'zero_falling']
    """

    def __init__(self, name: str, width: int = 1) -> None:
        super().__init__(name)
        n = check_int(width, name, "width", 1)
        self.declare_input("u", n)
        self.declare_output("y", lambda t, x, u, p: sign_of_mode(x, u[0], n), width=n)
        declare_sign_mode(self, n, "zero")
