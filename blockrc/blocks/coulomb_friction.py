"""Coulomb and viscous friction."""

from __future__ import annotations

import casadi as ca

from ..framework.block import LeafBlock
from ..framework.ports import SameAs
from ._checks import check_real


class CoulombFriction(LeafBlock):
    """Friction force of a velocity: a Coulomb jump plus a viscous slope.

    Ports
    -----
    v : input, width n (inferred) -- velocity [m/s or rad/s]
    f : output, width n -- friction force [N or N·m]

    Equations
    ---------
    f = coulomb * sign(v) + viscous * v

    Timing: inherited, with a witness ``v`` (both directions) per element, so the
    jump at ``v = 0`` ends an integration interval (see :class:`Sign`).

    Parameters
    ----------
    name : str
        Block name.
    coulomb : float
        Coulomb friction level, >= 0 (tunable). Default 1.
    viscous : float
        Viscous coefficient, >= 0 (tunable). Default 0.

    Examples
    --------
    >>> CoulombFriction("fr", 0.5, 0.1).parameters["coulomb"]
    array(0.5)
    """

    def __init__(self, name: str, coulomb: float = 1.0, viscous: float = 0.0) -> None:
        super().__init__(name)
        for key, value in (("coulomb", coulomb), ("viscous", viscous)):
            number = check_real(value, name, key)
            if number < 0:
                from ..errors import ParameterError

                raise ParameterError(f"{key} must not be negative", block=name, parameter=key, expected=">= 0", found=number)
            self.declare_parameter(key, number)
        self.declare_input("v", None)
        self.declare_output(
            "f", lambda t, x, u, p: p["coulomb"] * ca.sign(u[0]) + p["viscous"] * u[0], width=SameAs("v")
        )
        self.declare_witness("stick", lambda t, x, u, p: u[0], "both", width=SameAs("v"))
