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
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any, Iterable, Mapping, Optional, Sequence, Union

import numpy as np

from .errors import FmuError

_ELEMENT = re.compile(r"^(?P<base>.+)\[(?P<index>\s*\d+\s*(,\s*\d+\s*)*)\]$")
_IDENT_BAD = re.compile(r"[^A-Za-z0-9_]")

#: Real-valued variable types of FMI 2 and FMI 3.
REAL_TYPES = ("Real", "Float64", "Float32")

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
        return str(self.variables[0].type)

    @property
    def is_real(self) -> bool:
        return all(v.type in REAL_TYPES for v in self.variables)

    @property
    def unit(self) -> Optional[str]:
        return self.variables[0].unit

    @property
    def variable_names(self) -> list[str]:
        return [v.name for v in self.variables]

    def start(self) -> Optional[np.ndarray]:
        """The start values as floats (None if a variable has none)."""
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


def identifier(name: str) -> str:
    """A model variable name made into a port/parameter identifier."""
    ident = _IDENT_BAD.sub("_", name.strip())
    if not ident or ident[0].isdigit():
        ident = "_" + ident
    return ident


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
    return [VariableGroup(k, tuple(groups[k]), sum(variable_width(v) for v in groups[k])) for k in ordered]


def _all_indices(dims: tuple[int, ...]) -> list[tuple[int, ...]]:
    out: list[tuple[int, ...]] = [()]
    for n in dims:
        out = [i + (k,) for i in out for k in range(1, n + 1)]
    return out


__all__ = ["VariableGroup", "group_variables", "identifier", "parse_values", "variable_width", "REAL_TYPES"]
