"""The FMI variables of an exported diagram: names, value references, shapes, quantities.

One :class:`FmuVariables` object describes the interface of one export; both the
model description (``modelDescription.xml``) and the generated variable table of
the C code (``model.c``) are written from it, so they cannot disagree.

Naming (``variableNamingConvention="structured"``):

* FMI 3: a port, parameter or state part of width w > 1 is one array variable
  (``<Dimension start="w"/>``; a matrix parameter has two dimensions, its values
  row-major); width 1 is a scalar named like the port.
* FMI 2 (no arrays): ``name[1]`` ... ``name[w]``; a matrix parameter ``K`` of
  shape (r, c) gives ``K[i,j]`` in column-major order (CasADi's).
* States: ``<leaf>.<part>`` for the parts a block names
  (:class:`~blockrc.framework.quantities.StatePart`, e.g. ``arm.q``, ``arm.qd``),
  else ``<leaf>.x``; their derivatives ``der(<state>)`` (when requested).
* Event indicators (model exchange): the guard of each witness,
  ``<leaf>.<witness>`` (``ball.impact``), local and continuous; FMI 3 lists them
  as ``<EventIndicator>`` in the model structure.

Units, bounds, nominals and descriptions come from the export's ``quantities``
(by port, parameter or state name), then from the blocks' own
:class:`~blockrc.framework.quantities.Quantities`, and signal units also from
propagation along the wires (:mod:`blockrc.fmi.export.units`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping, Optional, Sequence, Union

import numpy as np

from ...blocks import Integrator, MovingAverage
from ...errors import ParameterError
from ...framework.events import Direction
from ...framework.flat import FlatSystem
from ...framework.layout import Layout
from ...framework.quantities import Quantity, StatePart, quantities_of
from .units import derivative_unit, infer_signal_units

#: Library blocks whose continuous state is one of their outputs (it has that output's unit).
STATE_IS_OUTPUT: dict[type, str] = {Integrator: "y", MovingAverage: "y"}

#: Kind codes shared with ``c/brc_model.h`` (BrcVarKind).
KIND_CODES = {"time": 0, "input": 1, "output": 2, "parameter": 3, "state": 4, "derivative": 5, "indicator": 6}


@dataclass(frozen=True)
class FmuVariable:
    """One FMI variable: a scalar, or (FMI 3) an array.

    Attributes
    ----------
    name : str
        FMI name (structured naming).
    value_reference : int
        Index into the C variable table (FMI 3 reserves 0 for time).
    kind : str
        ``"time"``, ``"input"``, ``"output"``, ``"parameter"``, ``"state"``,
        ``"derivative"`` or ``"indicator"``.
    indices : tuple of int
        Positions in the flat vector of the kind (ext, signals, p, xc, xdot, the
        guard elements), one
        per element in FMI order (row-major for FMI 3 arrays).
    shape : tuple of int
        ``()`` for a scalar, else the FMI 3 array dimensions.
    start : tuple of float or None
        Start values of the elements (inputs, parameters, states).
    quantity : Quantity
        Unit, ``min``, ``max``, ``nominal`` (and the block's description).
    description : str
        Human-readable origin (block path and port, parameter or state).
    state_of : int or None
        For a derivative: the value reference of its state.
    """

    name: str
    value_reference: int
    kind: str
    indices: tuple[int, ...]
    shape: tuple[int, ...] = ()
    start: Optional[tuple[float, ...]] = None
    quantity: Quantity = field(default_factory=Quantity)
    description: str = ""
    state_of: Optional[int] = None

    @property
    def index(self) -> int:
        """The first element's position (a scalar's only one)."""
        return self.indices[0]

    @property
    def unit(self) -> Optional[str]:
        return self.quantity.unit

    @property
    def size(self) -> int:
        return len(self.indices)

    @property
    def causality(self) -> str:
        return {"time": "independent", "input": "input", "output": "output", "parameter": "parameter"}.get(
            self.kind, "local"
        )

    @property
    def variability(self) -> str:
        return "tunable" if self.kind == "parameter" else "continuous"


def element_names(name: str, shape: tuple[int, ...]) -> list[str]:
    """FMI 2 names of the elements of a value of ``shape`` (column-major)."""
    if not shape or int(np.prod(shape)) == 1:
        return [name]
    if len(shape) == 1:
        return [f"{name}[{i + 1}]" for i in range(shape[0])]
    rows, cols = shape
    return [f"{name}[{i + 1},{j + 1}]" for j in range(cols) for i in range(rows)]


def _row_major(shape: tuple[int, ...]) -> list[int]:
    """Column-major flat positions of the elements of ``shape`` in row-major order."""
    if len(shape) < 2:
        return list(range(int(np.prod(shape)) if shape else 1))
    rows, cols = shape
    return [j * rows + i for i in range(rows) for j in range(cols)]


@dataclass
class FmuVariables:
    """All variables of one export, in value-reference order.

    Attributes
    ----------
    variables : list of FmuVariable
    warnings : list of str
        What the unit inference could not decide.
    """

    variables: list[FmuVariable] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)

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

    def state_nominals(self, n_states: int) -> np.ndarray:
        """Nominal of each continuous state (1 where none is declared)."""
        out = np.ones(n_states)
        for v in self.of_kind("state"):
            if v.quantity.nominal is not None:
                out[list(v.indices)] = abs(float(v.quantity.nominal))
        return out


class _Builder:
    """Appends variables of one FMI version (scalars per element in FMI 2, arrays in FMI 3)."""

    def __init__(self, fmi_version: int) -> None:
        self.version = fmi_version
        self.out: list[FmuVariable] = []

    def add(self, name: str, kind: str, flat_indices: Sequence[int], shape: tuple[int, ...],
            start: Optional[Union[Sequence[float], np.ndarray]], quantity: Quantity, description: str,
) -> list[FmuVariable]:
        """Add the value of ``shape`` whose column-major elements sit at ``flat_indices``."""
        size = len(flat_indices)
        starts = None if start is None else [float(x) for x in start]
        added = []
        if self.version == 3 or size == 1:
            order = _row_major(shape) if size > 1 else [0]
            dims = tuple(shape) if size > 1 else ()
            if len(dims) == 2 and 1 in dims:
                dims = (size,)
            added.append(FmuVariable(
                name, len(self.out), kind, tuple(int(flat_indices[k]) for k in order), dims,
                None if starts is None else tuple(starts[k] for k in order), quantity, description))
            self.out.append(added[-1])
        else:
            for k, el in enumerate(element_names(name, tuple(shape))):
                added.append(FmuVariable(
                    el, len(self.out), kind, (int(flat_indices[k]),), (), None if starts is None else (starts[k],),
                    quantity, description))
                self.out.append(added[-1])
        return added


def build_variables(
    flat: FlatSystem,
    layout: Layout,
    fmi_version: int,
    with_states: bool,
    with_derivatives: bool,
    parameters: Sequence[str],
    quantities: Mapping[str, Quantity],
    xc0: np.ndarray,
    p0: np.ndarray,
    with_indicators: bool = False,
) -> FmuVariables:
    """The variables of a diagram export.

    Parameters
    ----------
    flat, layout : FlatSystem, Layout
        The flattened diagram and its vector layout.
    fmi_version : {2, 3}
        FMI 3 gets the independent variable ``time`` at value reference 0 and arrays.
    with_states : bool
        Add the continuous states (local, settable before initialization).
    with_derivatives : bool
        Add the states' derivatives (model exchange).
    parameters : sequence of str
        ``"leaf/path.name"`` (path relative to the top diagram) of each exported
        parameter; its FMI name is ``name`` if that is unique, else ``leaf.path.name``.
    quantities : mapping
        Unit, bounds, nominal per FMI base name (port, parameter or state name,
        without ``[i]``); they win over the blocks' declarations.
    xc0, p0 : ndarray
        Start values of the states and of the flat parameter vector.
    with_indicators : bool
        Add the guards of the witnesses as event indicators (model exchange).
    """
    b = _Builder(fmi_version)
    signal_units = infer_signal_units(flat, quantities)
    if fmi_version == 3:
        b.add("time", "time", [0], (), None, Quantity("s"), "simulation time")
    for name, sl in layout.external.items():
        ext = flat.external_inputs[name]
        q = _signal_quantity(flat, ext.signal, signal_units.units, quantities.get(name))
        width = sl.stop - sl.start
        b.add(name, "input", range(sl.start, sl.stop), (width,), [0.0] * width, q,
              _describe("input", name, q, "", [f"{flat.leaves[li].path}.{flat.leaves[li].block.inputs[pi].name}"
                                                 for li, pi in ext.destinations][:1]))
    for name, sid in flat.outputs.items():
        sl = layout.signal[sid]
        q = _signal_quantity(flat, sid, signal_units.units, quantities.get(name))
        b.add(name, "output", range(sl.start, sl.stop), (sl.stop - sl.start,), None, q,
              _describe("output", name, q, flat.signals[sid].name, []))
    selected = [_parse_parameter(flat, spec) for spec in parameters]
    short = [name for _, name in selected]
    for (leaf_index, pname), spec in zip(selected, parameters):
        leaf = flat.leaves[leaf_index]
        base = pname if short.count(pname) == 1 else spec.replace("/", ".")
        declared = quantities_of(leaf.block).parameters.get(pname, Quantity())
        q = declared.merged(quantities.get(pname, Quantity())).merged(quantities.get(base, Quantity()))
        off = layout.params[leaf_index].start
        for shape_name, shape in layout.param_shapes[leaf_index].items():
            size = int(np.prod(shape)) if shape else 1
            if shape_name == pname:
                idx = list(range(off, off + size))
                b.add(base, "parameter", idx, tuple(shape) if shape else (), p0[idx], q,
                      f"{q.description + ': ' if q.description else ''}parameter {pname} of {leaf.path}")
            off += size
    if with_states:
        states = []
        for li in layout.continuous_leaves:
            leaf = flat.leaves[li]
            sl = layout.xc[li]
            rel = _relative(leaf.path)
            start = sl.start
            for part in _state_parts(flat, leaf.index, sl.stop - sl.start, signal_units.units):
                name = f"{rel}.{part.name}"
                q = part.quantity.merged(quantities.get(name, Quantity()))
                idx = list(range(start, start + part.size))
                words = q.description or "continuous state"
                states += b.add(name, "state", idx, (part.size,), xc0[idx], q, f"{words} of {leaf.path}")
                start += part.size
        for s in states if with_derivatives else []:
            q = Quantity(derivative_unit(s.unit), description=f"time derivative of {s.name}")
            b.out.append(FmuVariable(f"der({s.name})", len(b.out), "derivative", s.indices, s.shape, None, q,
                                     q.description, s.value_reference))
    if with_indicators:
        taken = {v.name for v in b.out}
        for slot in layout.witnesses:
            leaf = flat.leaves[slot.leaf]
            name = f"{_relative(leaf.path)}.{slot.spec.name}"
            if name in taken or any(n.startswith(name + "[") for n in taken):
                name += "_indicator"
            width = slot.elements.stop - slot.elements.start
            direction = Direction(slot.spec.direction).value
            b.add(name, "indicator", range(slot.elements.start, slot.elements.stop), (width,), None, Quantity(),
                  f"event indicator: guard of the witness {slot.spec.name!r} of {leaf.path} (fires {direction})")
    return FmuVariables(b.out, signal_units.warnings)


def _relative(path: str) -> str:
    """A leaf's path below the top diagram, dotted (``loop/plant`` -> ``plant``, ``a/b/c`` -> ``b.c``)."""
    return (path.split("/", 1)[1] if "/" in path else path).replace("/", ".")


def _signal_quantity(flat: FlatSystem, sid: int, units: Mapping[int, str], explicit: Optional[Quantity]) -> Quantity:
    """The inferred unit, with the bounds and description the first block at either
    end of the signal declares (its source first), and the export's override."""
    sig = flat.signals[sid]
    ends = [(flat.leaves[sig.leaf].block, flat.leaves[sig.leaf].block.outputs[sig.port].name)] if sig.leaf >= 0 else []
    ends += [(leaf.block, port.name) for leaf in flat.leaves
             for port, s in zip(leaf.block.inputs, leaf.input_signals) if s == sid]
    declared = next((q for q in (quantities_of(b).ports.get(port) for b, port in ends) if q is not None), Quantity())
    q = Quantity(units.get(sid), declared.min, declared.max, declared.nominal, declared.description)
    return q.merged(explicit) if explicit is not None else q


def _describe(kind: str, name: str, q: Quantity, signal: str, destinations: list[str]) -> str:
    where = f" ({signal})" if signal else (f" (to {destinations[0]})" if destinations else "")
    return f"{q.description + ': ' if q.description else ''}{kind} {name}{where}"


def _state_parts(flat: FlatSystem, leaf_index: int, size: int, units: Mapping[int, str]) -> tuple[StatePart, ...]:
    """The named parts of a leaf's continuous state (one part ``x`` if the block names none)."""
    leaf = flat.leaves[leaf_index]
    parts = quantities_of(leaf.block).state
    if parts:
        if sum(p.size for p in parts) != size:
            raise ParameterError(
                "the named parts of the state do not add up to its size", block=leaf.path, parameter="quantities",
                expected=size, found=[(p.name, p.size) for p in parts],
            )
        return parts
    output = STATE_IS_OUTPUT.get(type(leaf.block))
    if output is None:
        return (StatePart("x", size, Quantity()),)
    sid = leaf.output_signals[leaf.block.output_names.index(output)]
    return (StatePart("x", size, Quantity(units.get(sid), description=f"continuous state (the output {output})")),)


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
