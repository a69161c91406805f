"""Units of an exported diagram's signals: declared by blocks, carried along the wires.

A signal gets its unit from, in this order: the export's ``units=`` /
``quantities=`` (by exported port name), the quantities of the blocks it connects
(:mod:`blockrc.framework.quantities`: the source's output port, the destinations'
input ports), and propagation through blocks whose ports are related by a power
of seconds (:data:`TIME_POWER_RULES`): a zero-order hold has the same unit on
input and output, a lag difference divides by seconds, an integrator
multiplies. Relations are unified over the whole diagram (a union-find keeping
the power of seconds between each signal and its representative), so a unit
travels forwards and backwards: the RC controller's control points ``p`` get
``rad`` from the generator output they become, the controller's ``q_ref``.

Where declarations disagree (or a loop closes with a different power of
seconds, as in ``x' = r - x`` with an implicit unit gain) no unit is inferred
for any signal joined to the disagreement; the declared ports keep their own
units and the export reports a warning.

Unit names follow FMI: factors joined by ``.``, an exponent after the symbol,
one ``/`` before the denominator (``"N.m.s/rad"``, ``"m/s2"``, ``"1"``).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Mapping, Optional

from ...blocks import (
    FIR,
    Delay,
    Enable,
    Integrator,
    InternalModel,
    LagDifference,
    MovingAverage,
    Saturation,
    Selector,
    Sum,
    TransportDelay,
    UnitDelay,
    ZeroOrderHold,
)
from ...framework.flat import FlatSystem
from ...framework.quantities import Quantity, quantities_of

#: FMI BaseUnit exponents, in the order the names are written.
BASE_ORDER = ("kg", "m", "rad", "A", "K", "mol", "cd", "s")
#: Derived SI symbols blockrc models use, as base-unit exponents.
DERIVED = {
    "N": {"kg": 1, "m": 1, "s": -2},
    "J": {"kg": 1, "m": 2, "s": -2},
    "W": {"kg": 1, "m": 2, "s": -3},
    "Pa": {"kg": 1, "m": -1, "s": -2},
    "Hz": {"s": -1},
    "V": {"kg": 1, "m": 2, "s": -3, "A": -1},
}
_FACTOR = re.compile(r"^([A-Za-z]+)(-?\d+)?$")

#: Blocks whose output unit is the input unit times s**k, as {class: {output port: k}}; all
#: inputs of such a block share one unit (a sum).
TIME_POWER_RULES: dict[type, dict[str, int]] = {
    Sum: {"y": 0}, ZeroOrderHold: {"y": 0}, UnitDelay: {"y": 0}, Delay: {"y": 0}, TransportDelay: {"y": 0},
    Enable: {"y": 0}, FIR: {"y": 0}, InternalModel: {"y": 0}, Saturation: {"y": 0}, Selector: {"y": 0},
    MovingAverage: {"y": 0, "dy": -1}, LagDifference: {"y": -1}, Integrator: {"y": 1},
}


def base_exponents(unit: str) -> Optional[dict[str, int]]:
    """SI base-unit exponents of a unit name, or None if a symbol is unknown."""
    text = unit.strip()
    if text == "1":
        return {}
    num, slash, den = text.partition("/")
    if "/" in den or (slash and not den) or not num:
        return None
    out: dict[str, int] = {}
    for part, sign in ((num, 1), (den, -1)):
        if part in ("", "1"):
            continue
        for factor in part.split("."):
            m = _FACTOR.match(factor)
            if not m:
                return None
            symbol, power = m.group(1), int(m.group(2) or 1) * sign
            base = {symbol: 1} if symbol in BASE_ORDER else DERIVED.get(symbol)
            if base is None:
                return None
            for k, v in base.items():
                out[k] = out.get(k, 0) + v * power
    return {k: v for k, v in out.items() if v}


def unit_name(exponents: Mapping[str, int]) -> str:
    """The canonical FMI name of base-unit exponents (``{"rad": 1, "s": -2}`` -> ``"rad/s2"``)."""

    def factors(sign: int) -> str:
        parts = []
        for k in BASE_ORDER:
            e = exponents.get(k, 0) * sign
            if e > 0:
                parts.append(k if e == 1 else f"{k}{e}")
        return ".".join(parts)

    num, den = factors(1), factors(-1)
    if not den:
        return num or "1"
    return f"{num or '1'}/{den}"


@dataclass(frozen=True)
class _Unit:
    """A unit as exponents (known symbols) or as an opaque name with a power of seconds."""

    exponents: Optional[tuple[tuple[str, int], ...]]
    name: str
    seconds: int = 0

    @staticmethod
    def of(name: str) -> "_Unit":
        exps = base_exponents(name)
        return _Unit(None if exps is None else tuple(sorted(exps.items())), name)

    def times_seconds(self, k: int) -> "_Unit":
        if not k:
            return self
        if self.exponents is None:
            return _Unit(None, self.name, self.seconds + k)
        exps = dict(self.exponents)
        exps["s"] = exps.get("s", 0) + k
        return _Unit(tuple(sorted((a, b) for a, b in exps.items() if b)), "")

    def same(self, other: "_Unit") -> bool:
        if self.exponents is not None and other.exponents is not None:
            return self.exponents == other.exponents
        return self.exponents is None and other.exponents is None and (self.name, self.seconds) == (
            other.name, other.seconds)

    def written(self, names: Mapping[tuple[tuple[str, int], ...], str]) -> str:
        if self.exponents is None:
            k = self.seconds
            if not k:
                return self.name
            return f"{self.name}.s{k if k != 1 else ''}" if k > 0 else f"{self.name}/s{-k if k != -1 else ''}"
        return names.get(self.exponents) or unit_name(dict(self.exponents))


def derivative_unit(unit: Optional[str]) -> Optional[str]:
    """The unit of d/dt of a quantity in ``unit`` (``"rad"`` -> ``"rad/s"``)."""
    if unit is None:
        return None
    u = _Unit.of(unit).times_seconds(-1)
    return u.written({})


@dataclass
class SignalUnits:
    """The unit of each signal of a flat diagram (by signal id) and what could not be decided."""

    units: dict[int, str] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)


class _Unify:
    """Union-find over signals; unit(node) = unit(parent) * s**offset[node]."""

    def __init__(self, n: int) -> None:
        self.parent = list(range(n))
        self.offset = [0] * n
        self.conflicts: list[str] = []
        self.bad: set[int] = set()

    def find(self, a: int) -> tuple[int, int]:
        path = []
        while self.parent[a] != a:
            path.append(a)
            a = self.parent[a]
        root, acc = a, 0
        for node in reversed(path):  # compress, accumulating offsets from the root down
            acc += self.offset[node]
            self.offset[node] = acc
            self.parent[node] = root
        return root, self.offset[path[0]] if path else 0

    def relate(self, a: int, b: int, k: int, where: str) -> None:
        """unit(b) = unit(a) * s**k."""
        ra, oa = self.find(a)
        rb, ob = self.find(b)
        if ra == rb:
            if ob != oa + k:
                self.bad.add(ra)
                self.conflicts.append(f"{where} closes a loop with another power of seconds")
            return
        self.parent[rb] = ra
        self.offset[rb] = oa + k - ob
        if rb in self.bad:
            self.bad.add(ra)


def infer_signal_units(flat: FlatSystem, explicit: Mapping[str, Quantity]) -> SignalUnits:
    """Units of every signal of ``flat`` that has one (see the module docstring).

    ``explicit`` maps exported input and output names to quantities; they win over
    what the blocks declare for the same signal.
    """
    n = len(flat.signals)
    seeds: dict[int, list[tuple[_Unit, str]]] = {}
    fixed: dict[int, str] = {}

    def seed(sid: int, unit: Optional[str], where: str) -> None:
        if unit:
            seeds.setdefault(sid, []).append((_Unit.of(unit), where))

    for name, ext in flat.external_inputs.items():
        q = explicit.get(name)
        if q is not None and q.unit:
            fixed[ext.signal] = q.unit
    for name, sid in flat.outputs.items():
        q = explicit.get(name)
        if q is not None and q.unit:
            fixed[sid] = q.unit
    unify = _Unify(n)
    for leaf in flat.leaves:
        block = leaf.block
        declared = quantities_of(block).ports
        for out_port, sid in zip(block.outputs, leaf.output_signals):
            q = declared.get(out_port.name)
            seed(sid, q.unit if q else None, f"{leaf.path}.{out_port.name}")
        for in_port, sid in zip(block.inputs, leaf.input_signals):
            q = declared.get(in_port.name)
            seed(sid, q.unit if q else None, f"{leaf.path}.{in_port.name}")
        rule = TIME_POWER_RULES.get(type(block))
        if rule:
            inputs = list(leaf.input_signals)
            for a, b in zip(inputs, inputs[1:]):  # a Sum's inputs share one unit
                unify.relate(a, b, 0, f"{leaf.path}")
            for port, sid in zip(block.outputs, leaf.output_signals):
                if port.name in rule and inputs:
                    unify.relate(inputs[0], sid, rule[port.name], f"{leaf.path}.{port.name}")
    for sid, fixed_unit in fixed.items():
        seeds[sid] = [(_Unit.of(fixed_unit), "the export's units")]
    # the unit of each representative, from every seed of its component
    root_unit: dict[int, tuple[_Unit, str]] = {}
    names: dict[tuple[tuple[str, int], ...], str] = {}
    for sid, entries in seeds.items():
        root, off = unify.find(sid)
        for unit, where in entries:
            if unit.exponents is not None and unit.exponents not in names:
                names[unit.exponents] = unit.name
            at_root = unit.times_seconds(-off)
            known = root_unit.get(root)
            if known is None:
                root_unit[root] = (at_root, where)
            elif not known[0].same(at_root):
                unify.bad.add(root)
                unify.conflicts.append(f"{where} says {unit.written(names)!r} where {known[1]} implies otherwise")
    out = SignalUnits()
    for sid in range(n):
        root, off = unify.find(sid)
        if sid in fixed:
            out.units[sid] = fixed[sid]
        elif root in unify.bad:
            own = seeds.get(sid)
            if own and all(u.same(own[0][0]) for u, _ in own):
                out.units[sid] = own[0][0].written(names)
        elif root in root_unit:
            out.units[sid] = root_unit[root][0].times_seconds(off).written(names)
    out.warnings = [f"no unit inferred where the units disagree: {c}" for c in dict.fromkeys(unify.conflicts)]
    return out


__all__ = ["SignalUnits", "infer_signal_units", "base_exponents", "unit_name", "derivative_unit",
           "TIME_POWER_RULES"]
