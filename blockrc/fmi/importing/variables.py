"""Model variables as ports and parameters: grouping, naming, start values.

Port and parameter names come from the model description:

* an FMI 3 array variable (``<Dimension>``) is one port of its size;
* scalar variables named ``base[i]`` (FMI 2's structured naming, also ``base[i,j]``)
  are grouped into one port ``base`` whose elements are in index order; the
  indices must be complete (``1..n``);
* any other scalar variable is a port of width 1;
* names are made identifiers by replacing every other character with ``_``
  (``a.b`` -> ``a_b``);
* an explicit ``port_map={"port": ["var1", "var2"], ...}`` overrides the grouping
  for the variables it names.

The variables of one group share one FMI type. Types are sorted into *kinds*
(:data:`KINDS`): ``real``, ``integer``, ``boolean`` and ``enumeration`` values
travel as blockrc signals and parameters (float vectors), converted at the FMU
boundary by :func:`to_fmu` (and read back as floats); ``string``, ``binary`` and
``clock`` variables are not signals (see ``docs/fmi-import.md``).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any, Iterable, Mapping, Optional, Sequence, Union

import numpy as np

from ...framework.names import identifier
from .errors import FmuError

_ELEMENT = re.compile(r"^(?P<base>.+)\[(?P<index>\s*\d+\s*(,\s*\d+\s*)*)\]$")

#: Real-valued variable types of FMI 2 and FMI 3.
REAL_TYPES = ("Real", "Float64", "Float32")

#: The kind of each FMI 2 / FMI 3 variable type.
KINDS = {
    "Real": "real", "Float64": "real", "Float32": "real",
    "Integer": "integer", "Int8": "integer", "UInt8": "integer", "Int16": "integer", "UInt16": "integer",
    "Int32": "integer", "UInt32": "integer", "Int64": "integer", "UInt64": "integer",
    "Boolean": "boolean", "Enumeration": "enumeration",
    "String": "string", "Binary": "binary", "Clock": "clock",
}
#: Kinds whose values are blockrc signals and parameters (float vectors).
NUMERIC_KINDS = ("real", "integer", "boolean", "enumeration")

#: Integer range of each integer type, for the checks of :func:`to_fmu`
#: (FMI 2 ``Integer`` and ``Enumeration`` are 32 bit, FMI 3 enumerations 64 bit).
_RANGES = {
    "Int8": (-2**7, 2**7 - 1), "UInt8": (0, 2**8 - 1), "Int16": (-2**15, 2**15 - 1), "UInt16": (0, 2**16 - 1),
    "Int32": (-2**31, 2**31 - 1), "UInt32": (0, 2**32 - 1), "Int64": (-2**63, 2**63 - 1), "UInt64": (0, 2**64 - 1),
    "Integer": (-2**31, 2**31 - 1),
}

PortMap = Mapping[str, Union[str, Sequence[str]]]


@dataclass(frozen=True)
class VariableGroup:
    """Model variables that form one port or one parameter.

    Attributes
    ----------
    name : str
        Port or parameter name (an identifier).
    variables : tuple
        FMPy ``ModelVariable`` objects, in element order.
    width : int
        Number of scalar values (FMI 3 arrays count all elements).
    """

    name: str
    variables: tuple[Any, ...]
    width: int

    @property
    def value_references(self) -> list[int]:
        """One value reference per variable (an FMI 3 array has one for all elements)."""
        return [v.valueReference for v in self.variables]

    @property
    def type_name(self) -> str:
        """The FMI type of the group's variables (``"Float64"``, ``"Integer"``, ...)."""
        return str(self.variables[0].type)

    @property
    def kind(self) -> str:
        """``"real"``, ``"integer"``, ``"boolean"``, ``"enumeration"``, ``"string"``, ``"binary"`` or ``"clock"``."""
        return KINDS.get(self.type_name, "unknown")

    @property
    def is_real(self) -> bool:
        return all(v.type in REAL_TYPES for v in self.variables)

    @property
    def is_numeric(self) -> bool:
        """Whether the values travel as blockrc signals (real, integer, boolean, enumeration)."""
        return self.kind in NUMERIC_KINDS

    @property
    def unit(self) -> Optional[str]:
        return self.variables[0].unit

    @property
    def variable_names(self) -> list[str]:
        return [v.name for v in self.variables]

    def start(self) -> Optional[np.ndarray]:
        """The start values as floats (None if a variable has none, or the group is not numeric)."""
        if not self.is_numeric:
            return None
        values: list[float] = []
        for v in self.variables:
            if v.start is None:
                return None
            values.extend(parse_values(v.start, v.type))
        return np.asarray(values, dtype=float)


def parse_values(text: Any, type_name: str) -> list[float]:
    """Start attribute (``"0.5 2.0"``, ``"true"``, a number) as a list of floats."""
    if isinstance(text, (int, float, bool)):
        return [float(text)]
    parts = str(text).split()
    out = []
    for p in parts:
        if type_name == "Boolean":
            out.append(1.0 if p.lower() in ("true", "1") else 0.0)
        else:
            out.append(float(p))
    return out


def to_fmu(type_name: str, values: np.ndarray, fmi_major: int) -> tuple[np.ndarray, Optional[int]]:
    """Float values made into values of FMI type ``type_name``.

    Real types pass as they are; integer types and enumerations are rounded to
    the nearest integer (halves to even, ``numpy.rint``); booleans are
    ``value != 0``. Returns ``(values, bad)``: ``bad`` is the index of the
    first value that is NaN, infinite or outside the integer type's range, or None.
    """
    kind = KINDS.get(type_name)
    if kind == "real":
        return values, None
    if kind == "boolean":
        return values != 0.0, None
    rounded = np.rint(values)
    low, high = integer_range(type_name, fmi_major)
    ok = np.isfinite(rounded) & (rounded >= low) & (rounded <= high)
    if not ok.all():
        return rounded, int(np.flatnonzero(~ok)[0])
    return rounded, None


def integer_range(type_name: str, fmi_major: int) -> tuple[int, int]:
    """The range of an integer or enumeration type (FMI 2 enumerations: 32 bit)."""
    if type_name == "Enumeration":
        return _RANGES["Int32"] if fmi_major == 2 else _RANGES["Int64"]
    return _RANGES[type_name]


def _element(name: str) -> tuple[str, Optional[tuple[int, ...]]]:
    m = _ELEMENT.match(name)
    if not m:
        return name, None
    return m.group("base"), tuple(int(i) for i in m.group("index").split(","))


def variable_width(v: Any) -> int:
    """Number of scalar values of a variable (FMI 3 arrays: product of dimensions)."""
    shape = getattr(v, "shape", None) or ()
    return int(np.prod(shape)) if shape else 1


def group_variables(variables: Iterable[Any], fmu: str, what: str, port_map: Optional[PortMap] = None) -> list[VariableGroup]:
    """Group ``variables`` into named ports/parameters (see the module docstring).

    Parameters
    ----------
    variables : iterable of ModelVariable
        In model-description order.
    fmu : str
        FMU label for messages.
    what : str
        ``"input"``, ``"output"`` or ``"parameter"``, for messages.
    port_map : mapping, optional
        ``name -> variable name(s)``: explicit groups.
    """
    variables = list(variables)
    by_name = {v.name: v for v in variables}
    groups: dict[str, list[Any]] = {}
    taken: set[str] = set()
    for port, names in (port_map or {}).items():
        names = [names] if isinstance(names, str) else list(names)
        missing = [n for n in names if n not in by_name]
        if missing:
            raise FmuError(
                f"port map names {what} variables the FMU does not have", fmu=fmu, port=port, found=missing,
                expected=f"{what} variables {sorted(by_name)[:20]}",
            )
        groups[identifier(port)] = [by_name[n] for n in names]
        taken.update(names)
    elements: dict[str, list[tuple[tuple[int, ...], Any]]] = {}
    order: list[str] = []
    for v in variables:
        if v.name in taken:
            continue
        base, index = _element(v.name)
        if index is None or variable_width(v) != 1:
            key = identifier(v.name)
            if key in groups or key in elements:
                raise FmuError(
                    f"two {what} variables map to the same name", fmu=fmu, port=key, found=v.name,
                    hint="give an explicit port_map",
                )
            groups[key] = [v]
            order.append(key)
            continue
        key = identifier(base)
        if key in groups:
            raise FmuError(f"two {what} variables map to the same name", fmu=fmu, port=key, found=v.name, hint="give an explicit port_map")
        if key not in elements:
            order.append(key)
        elements.setdefault(key, []).append((index, v))
    for key, items in elements.items():
        items.sort(key=lambda item: item[0])
        indices = [i for i, _ in items]
        dims = tuple(max(i[d] for i in indices) for d in range(len(indices[0])))
        full = sorted(_all_indices(dims))
        if indices != full:
            raise FmuError(
                f"the elements of {what} {key!r} do not form a complete array", fmu=fmu, port=key,
                expected=f"indices {full[:6]}{'...' if len(full) > 6 else ''}", found=[v.name for _, v in items][:6],
                hint="give an explicit port_map={'name': [variable names]}",
            )
        groups[key] = [v for _, v in items]
    ordered = [k for k in groups if k not in order] + order
    for key in ordered:
        types = sorted({str(getattr(v, "type", "")) for v in groups[key]})
        if len(types) > 1:
            raise FmuError(
                f"the variables of {what} {key!r} have different types", fmu=fmu, port=key, found=types,
                expected="one FMI type per port or parameter", hint="give an explicit port_map with one type per name",
            )
    return [VariableGroup(k, tuple(groups[k]), sum(variable_width(v) for v in groups[k])) for k in ordered]


def _all_indices(dims: tuple[int, ...]) -> list[tuple[int, ...]]:
    out: list[tuple[int, ...]] = [()]
    for n in dims:
        out = [i + (k,) for i in out for k in range(1, n + 1)]
    return out


__all__ = [
    "KINDS", "NUMERIC_KINDS", "REAL_TYPES", "VariableGroup", "group_variables", "identifier", "integer_range",
    "parse_values", "to_fmu", "variable_width",
]
