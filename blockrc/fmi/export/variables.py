"""The FMI variables of an exported diagram: names, value references, causality.

One :class:`FmuVariables` object describes the interface of one export; both the
model description (``modelDescription.xml``) and the generated variable table of
the C code (``model.c``) are written from it, so they cannot disagree.

Naming (``variableNamingConvention="structured"``): a port of width 1 is one
variable named like the port; a port of width w > 1 gives ``name[1]`` ...
``name[w]``. Parameters are flattened column-major (CasADi's order); a matrix
parameter ``K`` of shape (r, c) gives ``K[i,j]``. States are ``<leaf>.x[i]`` and
their derivatives ``der(<leaf>.x[i])`` (derivatives in model exchange only).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping, Optional, Sequence

import numpy as np

from ...errors import ParameterError
from ...framework.flat import FlatSystem
from ...framework.layout import Layout

#: Kind codes shared with ``c/brc_model.h`` (BrcVarKind).
KIND_CODES = {"time": 0, "input": 1, "output": 2, "parameter": 3, "state": 4, "derivative": 5}


@dataclass(frozen=True)
class FmuVariable:
    """One scalar FMI variable.

    Attributes
    ----------
    name : str
        FMI name (structured naming).
    value_reference : int
        Index into the C variable table (FMI 3 reserves 0 for time).
    kind : str
        ``"time"``, ``"input"``, ``"output"``, ``"parameter"``, ``"state"`` or
        ``"derivative"``.
    index : int
        Position in the flat vector the kind refers to (ext, signals, p, xc, xdot).
    start : float or None
        Start value (inputs, parameters, states).
    unit : str or None
        Unit name, declared in the model description's unit definitions.
    description : str
        Human-readable origin (block path and port or parameter).
    state_of : int or None
        For a derivative: the value reference of its state.
    """

    name: str
    value_reference: int
    kind: str
    index: int
    start: Optional[float] = None
    unit: Optional[str] = None
    description: str = ""
    state_of: Optional[int] = None

    @property
    def causality(self) -> str:
        return {"time": "independent", "input": "input", "output": "output", "parameter": "parameter"}.get(
            self.kind, "local"
        )

    @property
    def variability(self) -> str:
        return "tunable" if self.kind == "parameter" else "continuous"


def element_names(name: str, shape: tuple[int, ...]) -> list[str]:
    """FMI names of the elements of a value of ``shape`` (column-major)."""
    if not shape or int(np.prod(shape)) == 1:
        return [name]
    if len(shape) == 1:
        return [f"{name}[{i + 1}]" for i in range(shape[0])]
    rows, cols = shape
    return [f"{name}[{i + 1},{j + 1}]" for j in range(cols) for i in range(rows)]


@dataclass
class FmuVariables:
    """All variables of one export, in value-reference order."""

    variables: list[FmuVariable] = field(default_factory=list)

    def of_kind(self, kind: str) -> list[FmuVariable]:
        return [v for v in self.variables if v.kind == kind]

    def by_name(self, name: str) -> FmuVariable:
        for v in self.variables:
            if v.name == name:
                return v
        raise KeyError(name)

    @property
    def units(self) -> list[str]:
        return sorted({v.unit for v in self.variables if v.unit})


def build_variables(
    flat: FlatSystem,
    layout: Layout,
    fmi_version: int,
    with_states: bool,
    with_derivatives: bool,
    parameters: Sequence[str],
    units: Mapping[str, str],
    xc0: np.ndarray,
    p0: np.ndarray,
) -> FmuVariables:
    """The variables of a diagram export.

    Parameters
    ----------
    flat, layout : FlatSystem, Layout
        The flattened diagram and its vector layout.
    fmi_version : {2, 3}
        FMI 3 gets the independent variable ``time`` at value reference 0.
    with_states : bool
        Add the continuous states (local, settable before initialization).
    with_derivatives : bool
        Add the states' derivatives (model exchange).
    parameters : sequence of str
        ``"leaf/path.name"`` (path relative to the top diagram) of each exported
        parameter; its FMI name is ``name`` if that is unique, else ``leaf.path.name``.
    units : mapping
        Unit per FMI base name (port or parameter name, without ``[i]``).
    xc0, p0 : ndarray
        Start values of the states and of the flat parameter vector.
    """
    out: list[FmuVariable] = []

    def add(name: str, kind: str, index: int, **kw: object) -> FmuVariable:
        var = FmuVariable(name, len(out), kind, index, **kw)  # type: ignore[arg-type]
        out.append(var)
        return var

    if fmi_version == 3:
        add("time", "time", 0, unit="s", description="simulation time")
    for name, sl in layout.external.items():
        for k, el in enumerate(element_names(name, (sl.stop - sl.start,))):
            add(el, "input", sl.start + k, start=0.0, unit=units.get(name), description=f"input {name}")
    for name, sid in flat.outputs.items():
        sl = layout.signal[sid]
        for k, el in enumerate(element_names(name, (sl.stop - sl.start,))):
            add(el, "output", sl.start + k, unit=units.get(name),
                description=f"output {name} ({flat.signals[sid].name})")
    selected = [_parse_parameter(flat, spec) for spec in parameters]
    short = [name for _, name in selected]
    for (leaf_index, pname), spec in zip(selected, parameters):
        leaf = flat.leaves[leaf_index]
        base = pname if short.count(pname) == 1 else spec.replace("/", ".")
        off = layout.params[leaf_index].start
        for shape_name, shape in layout.param_shapes[leaf_index].items():
            size = int(np.prod(shape)) if shape else 1
            if shape_name == pname:
                for k, el in enumerate(element_names(base, shape)):
                    add(el, "parameter", off + k, start=float(p0[off + k]), unit=units.get(pname) or units.get(base),
                        description=f"parameter {pname} of {leaf.path}")
            off += size
    if with_states:
        states = []
        for li in layout.continuous_leaves:
            leaf = flat.leaves[li]
            sl = layout.xc[li]
            rel = leaf.path.split("/", 1)[1] if "/" in leaf.path else leaf.path
            for k, el in enumerate(element_names(f"{rel.replace('/', '.')}.x", (sl.stop - sl.start,))):
                states.append(add(el, "state", sl.start + k, start=float(xc0[sl.start + k]),
                                  description=f"continuous state of {leaf.path}"))
        for s in states if with_derivatives else []:
            add(f"der({s.name})", "derivative", s.index, state_of=s.value_reference,
                description=f"derivative of {s.name}")
    return FmuVariables(out)


def _parse_parameter(flat: FlatSystem, spec: str) -> tuple[int, str]:
    path, _, name = spec.rpartition(".")
    if not path:
        raise ParameterError("a parameter is named 'leaf/path.name'", parameter="parameters", found=repr(spec))
    leaf = flat.leaf(path)
    if name not in leaf.block.parameters:
        raise ParameterError(
            "the block has no such parameter", block=leaf.path, parameter=name,
            expected=f"one of {sorted(leaf.block.parameters)}", found=repr(name),
        )
    return leaf.index, name
