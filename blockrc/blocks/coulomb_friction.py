"""Coulomb and viscous friction."""

from __future__ import annotations

from ..errors import ParameterError
from ..framework.block import LeafBlock
from ..framework.checks import check_int, check_real
from .sign import declare_sign_mode, sign_of_mode


class CoulombFriction(LeafBlock):
    """Friction force of a velocity: a Coulomb jump plus a viscous slope.

    Ports
    -----
    v : input, width ``width`` -- velocity [m/s or rad/s]
    f : output, width ``width`` -- friction force [N or N·m]

    Equations
    ---------
    f = coulomb * sign(v) + viscous * v, with sign(v) switching at the located
    zero crossings of v (see :class:`Sign`).

    Timing: inherited, with the witnesses ``stick_rising`` and ``stick_falling``
    (v, one per element), so the jump at ``v = 0`` ends an integration interval.

    Parameters
    ----------
    name : str
        Block name.
    coulomb : float
        Coulomb friction level, >= 0 (tunable). Default 1.
    viscous : float
        Viscous coefficient, >= 0 (tunable). Default 0.
    width : int
        Signal width. Default 1.

    Examples
    --------
    >>> CoulombFriction("fr", 0.5, 0.1).parameters["coulomb"]
    array(0.5)
    """

    def __init__(self, name: str, coulomb: float = 1.0, viscous: float = 0.0, width: int = 1) -> None:
        super().__init__(name)
        for key, value in (("coulomb", coulomb), ("viscous", viscous)):
            number = check_real(value, name, key)
            if number < 0:
                raise ParameterError(f"{key} must not be negative", block=name, parameter=key, expected=">= 0", found=number)
            self.declare_parameter(key, number)
        n = check_int(width, name, "width", 1)
        self.declare_input("v", n)
        self.declare_output("f", lambda t, x, u, p: p["coulomb"] * sign_of_mode(x, u[0], n) + p["viscous"] * u[0], width=n)
        declare_sign_mode(self, n, "stick")
