"""Units of a diagram's signals, from the units its blocks declare on their ports.

A leaf block declares a unit per port (``declare_output(..., unit="rad")``) or
says how an output's unit follows from its inputs: ``SameAs("u")`` (a hold, a
delay, a moving average), ``PerSecond("u")`` (a difference quotient: ``rad`` ->
``rad/s``), ``AnyInput()`` (a sum: the unit its inputs share). :func:`signal_units`
resolves them over the flattened diagram, through subsystems, by propagation
along the wires; an exported input takes the unit declared by the ports it
feeds. Units are names in the FMI spelling (``rad``, ``rad/s``, ``N.m``); blockrc
does not convert them, it labels plots and exports with them.
"""

from __future__ import annotations

from typing import Optional

from .flat import FlatSystem
from .ports import AnyInput, PerSecond, SameAs


def per_second(unit: str) -> str:
    """The unit of a rate of ``unit``: ``rad`` -> ``rad/s``, ``rad/s`` -> ``rad/s2``, ``m/s2`` -> ``m/s3``."""
    base, sep, tail = unit.rpartition("/s")
    if sep and (tail == "" or tail.isdigit()):
        return f"{base}/s{int(tail or 1) + 1}"
    return f"{unit}/s" if unit not in ("", "1") else "1/s"


def signal_units(flat: FlatSystem) -> dict[int, Optional[str]]:
    """Unit of every signal of ``flat`` (by signal id), ``None`` where nothing is declared."""
    units: dict[int, Optional[str]] = {}
    for name, ext in flat.external_inputs.items():
        declared = [flat.leaves[li].block.inputs[pi].unit for li, pi in ext.destinations]
        known = [u for u in declared if u]
        units[ext.signal] = known[0] if known and all(u == known[0] for u in known) else None
    pending = []
    for leaf in flat.leaves:
        for port in leaf.block.outputs:
            sid = leaf.output_signals[port.index]
            if isinstance(port.unit, str) or port.unit is None:
                units[sid] = port.unit
            else:
                units[sid] = None
                pending.append((leaf, port))
    for _ in range(len(pending) + 1):  # each pass resolves at least one more link of a chain
        changed = False
        for leaf, port in pending:
            sid = leaf.output_signals[port.index]
            unit = _derived(flat, leaf, port.unit, units)
            if unit != units[sid]:
                units[sid] = unit
                changed = True
        if not changed:
            break
    return units


def _input_unit(flat: FlatSystem, leaf: object, index: int, units: dict[int, Optional[str]]) -> Optional[str]:
    """The unit at input ``index`` of ``leaf``: its source signal's, else the one the port declares."""
    source = units.get(leaf.input_signals[index])  # type: ignore[attr-defined]
    return source or leaf.block.inputs[index].unit  # type: ignore[attr-defined]


def _derived(flat: FlatSystem, leaf: object, rule: object, units: dict[int, Optional[str]]) -> Optional[str]:
    names = leaf.block.input_names  # type: ignore[attr-defined]
    if isinstance(rule, (SameAs, PerSecond)):
        if rule.input_name not in names:
            return None
        unit = _input_unit(flat, leaf, names.index(rule.input_name), units)
        return None if unit is None else (unit if isinstance(rule, SameAs) else per_second(unit))
    if isinstance(rule, AnyInput):
        known = {u for u in (_input_unit(flat, leaf, i, units) for i in range(len(names))) if u}
        return known.pop() if len(known) == 1 else None
    return None


def unit_of(flat: FlatSystem, name: str) -> Optional[str]:
    """Unit of the signal ``name`` (an exported output or ``path.port``), ``None`` if not declared."""
    return signal_units(flat).get(flat.signal(name).id)
