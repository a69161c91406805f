"""Physical quantities of a block: units, bounds and names of ports, parameters and state.

A leaf block may describe what its numbers mean by setting ``self.quantities`` in
its constructor (a :class:`Quantities`). Nothing in the simulation reads it; the
FMU export writes it into the model description (units, ``min`` / ``max`` /
``nominal``, the names and descriptions of the state) and propagates the units
along the wires (``blockrc/fmi/export/units.py``).

Units are written as in FMI: ``"rad"``, ``"rad/s"``, ``"N.m"``, ``"kg.m2"``,
``"m/s2"``, ``"1"`` (dimensionless).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping, Optional

from ..errors import ParameterError


@dataclass(frozen=True)
class Quantity:
    """What one port, parameter or piece of state means physically.

    Parameters
    ----------
    unit : str, optional
        Unit name (FMI syntax).
    min, max : float, optional
        Bounds of every element (a value outside is invalid).
    nominal : float, optional
        Typical magnitude (solvers scale by it).
    description : str
        What it is, in words.
    """

    unit: Optional[str] = None
    min: Optional[float] = None
    max: Optional[float] = None
    nominal: Optional[float] = None
    description: str = ""

    def merged(self, other: "Quantity") -> "Quantity":
        """This quantity with the fields ``other`` sets taken from ``other``."""
        return Quantity(
            other.unit if other.unit is not None else self.unit,
            other.min if other.min is not None else self.min,
            other.max if other.max is not None else self.max,
            other.nominal if other.nominal is not None else self.nominal,
            other.description or self.description,
        )


@dataclass(frozen=True)
class StatePart:
    """A named slice of a block's continuous state (e.g. the arm's ``q`` and ``qd``).

    Parameters
    ----------
    name : str
        Name of the part (the FMU names the state ``<block>.<name>``).
    size : int
        Number of elements.
    quantity : Quantity
        Unit, bounds and description of every element.
    """

    name: str
    size: int
    quantity: Quantity = field(default_factory=Quantity)


@dataclass(frozen=True)
class Quantities:
    """A block's declarations: ports and parameters by name, the state by parts.

    Parameters
    ----------
    ports : mapping of str to Quantity
        By input or output port name.
    parameters : mapping of str to Quantity
        By parameter name.
    state : tuple of StatePart
        The continuous state in order; the sizes must add up to the state's size.
    """

    ports: Mapping[str, Quantity] = field(default_factory=dict)
    parameters: Mapping[str, Quantity] = field(default_factory=dict)
    state: tuple[StatePart, ...] = ()


NO_QUANTITIES = Quantities()


def quantities_of(block: Any) -> Quantities:
    """The :class:`Quantities` a block declares (empty if none)."""
    declared = getattr(block, "quantities", None)
    if declared is None:
        return NO_QUANTITIES
    if not isinstance(declared, Quantities):
        raise ParameterError("a block's quantities must be a Quantities object", block=getattr(block, "name", "?"),
                             parameter="quantities", found=type(declared).__name__)
    return declared


def as_quantity(value: Any, what: str) -> Quantity:
    """A :class:`Quantity` from a Quantity, a unit string or a mapping of its fields."""
    if isinstance(value, Quantity):
        return value
    if isinstance(value, str):
        return Quantity(unit=value)
    if isinstance(value, Mapping):
        unknown = sorted(set(value) - {"unit", "min", "max", "nominal", "description"})
        if unknown:
            raise ParameterError("unknown fields of a quantity", parameter=what, found=unknown,
                                 expected="unit, min, max, nominal, description")
        return Quantity(**dict(value))
    raise ParameterError("a quantity is a Quantity, a unit string or a mapping", parameter=what,
                         found=type(value).__name__)


__all__ = ["Quantity", "StatePart", "Quantities", "quantities_of", "as_quantity"]
