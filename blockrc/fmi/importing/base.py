"""What both FMU blocks share: ports, parameters and start values from the FMU.

Numeric variables (Real, Integer, Boolean, Enumeration) are ports and block
parameters; ``String``, ``Binary`` and ``Clock`` inputs and outputs are not, and
connecting one raises an error naming it (``docs/fmi-import.md``, "Variable types").

The block object is part of the immutable diagram: it holds the checked FMU
archive, the variable groups and the default values. FMU *instances* are
run-time resources; they are created per run and kept in a
:class:`~blockrc.fmi.importing.run_instances.RunInstances`, the block's run resource (see
``docs/fmi-import.md``).
"""

from __future__ import annotations

from types import MappingProxyType
from typing import Any, Mapping, Optional, Sequence

import numpy as np

from ...errors import ParameterError
from ...framework.block import LeafBlock
from ...framework.names import identifier
from .archive import FmuArchive, open_fmu
from .errors import FmuError
from .instance import FmuInstance
from .run_instances import BlockRuns
from .variables import PortMap, VariableGroup, group_variables, variable_width

Settings = list[tuple[VariableGroup, Any]]


def check_port_map(port_map: Any, block: str, fmu: str) -> PortMap:
    """``port_map`` (``None`` for none) if it maps port names to variable names, else a ParameterError."""
    if port_map is None:
        return {}
    good = isinstance(port_map, Mapping) and all(
        isinstance(port, str) and (isinstance(v, str) or (isinstance(v, (list, tuple)) and v
                                                           and all(isinstance(n, str) for n in v)))
        for port, v in port_map.items())
    if not good:
        raise ParameterError("port_map must map port names to variable names", block=block, fmu=fmu,
                             parameter="port_map", expected="a dict such as {'u': ['u[1]', 'u[2]']}",
                             found=repr(port_map)[:80])
    return port_map


def _split_port_map(port_map: Optional[PortMap], names: set[str]) -> dict[str, Any]:
    out = {}
    for port, vars_ in (port_map or {}).items():
        listed = [vars_] if isinstance(vars_, str) else list(vars_)
        if all(v in names for v in listed):
            out[port] = listed
    return out


class FmuBlockBase(LeafBlock):
    """Common constructor of :class:`CoSimulationFmu` and :class:`ModelExchangeFmu`.

    Parameters
    ----------
    name : str
        Block name.
    fmu : str, Path or FmuArchive
        The FMU file.
    kind : {"me", "cs"}
        The interface used.
    parameters : mapping, optional
        Parameter values by group name (``"T"``, a vector) or variable name
        (``"T[1]"``, ``"fail_status"``). Numeric parameters (Real, Integer,
        Boolean, Enumeration) become block parameters with these defaults
        (tunable per context, converted and applied at each run's
        initialisation); ``String`` (``str``) and ``Binary`` (``bytes``)
        parameters are fixed settings.
    start_values : mapping, optional
        Start values of any variable (states, inputs -- also ``String`` and
        ``Binary`` inputs, which are not ports --, parameters), by group or
        variable name, set before initialisation.
    port_map : mapping, optional
        ``port -> variable name(s)`` overriding the automatic grouping.
    build_from_sources : bool
        Build a missing platform binary from the FMU's ``sources/`` (FMPy's
        CMake build, in the private extraction folder).
    """

    def __init__(
        self, name: str, fmu: Any, kind: str, *, parameters: Optional[Mapping[str, Any]] = None,
        start_values: Optional[Mapping[str, Any]] = None, port_map: Optional[PortMap] = None,
        build_from_sources: bool = False,
    ) -> None:
        super().__init__(name, symbolic=False)
        self.archive = fmu if isinstance(fmu, FmuArchive) else open_fmu(fmu)
        self.kind = kind
        # fails early: wrong interface, no binary for this platform (or its build failed)
        self.archive.extract_for(kind, build_from_sources)
        md = self.archive.model_description
        label = self.archive.label
        variables = [v for v in md.modelVariables if getattr(v, "alias", None) is None]
        self._variables = {v.name: v for v in variables}
        ins = [v for v in variables if v.causality == "input"]
        outs = [v for v in variables if v.causality == "output"]
        pars = [v for v in variables if v.causality == "parameter" and v.variability in ("fixed", "tunable")]
        port_map = check_port_map(port_map, name, label)
        in_map = _split_port_map(port_map, {v.name for v in ins})
        out_map = _split_port_map(port_map, {v.name for v in outs})
        unplaced = [port for port in (port_map or {}) if port not in in_map and port not in out_map]
        if unplaced:
            raise FmuError(
                "port map names variables that are not all inputs or all outputs of the FMU", block=name, fmu=label,
                port=unplaced, expected=f"inputs {[v.name for v in ins][:12]} or outputs {[v.name for v in outs][:12]}",
            )
        in_groups = group_variables(ins, label, "input", in_map)
        out_groups = group_variables(outs, label, "output", out_map)
        #: Input ports: numeric input groups (real, integer, boolean, enumeration).
        self.input_groups = [g for g in in_groups if g.is_numeric]
        #: Output ports: numeric output groups.
        self.output_groups = [g for g in out_groups if g.is_numeric]
        #: Inputs and outputs that are not signals (String, Binary, Clock): ``{(causality, name): group}``.
        self._unsupported = {(g.variables[0].causality, g.name): g for g in in_groups + out_groups if not g.is_numeric}
        #: Outputs left out because they are not numeric.
        self.skipped_outputs = [g.name for g in out_groups if not g.is_numeric]
        groups = group_variables(pars, label, "parameter")
        self.parameter_groups = [g for g in groups if g.is_numeric]
        self._fixed_settings: Settings = []
        self._start_settings: Settings = []
        defaults: dict[str, Any] = {g.name: g.start() for g in self.parameter_groups}
        for g in self.parameter_groups:
            if defaults[g.name] is None:
                raise FmuError("a parameter has no start value", block=name, fmu=label, parameter=g.name)
        by_var = {v.name: g for g in groups for v in g.variables}
        other = {g.name: g for g in groups if not g.is_numeric}
        for key, value in _mapping(parameters, "parameters", name, label).items():
            if self._set_default(defaults, by_var, key, value):
                continue
            if key in other or key in by_var:
                g = other.get(key) or by_var[key]
                single = g if key in other else VariableGroup(key, (self._variables[key],), 1)
                self._fixed_settings.append((single, self._setting(key, value, single)))
                continue
            raise FmuError(
                "no such parameter in the FMU", block=name, fmu=label, parameter=key,
                expected=f"one of {sorted(defaults) + sorted(other)}",
            )
        for key, value in _mapping(start_values, "start_values", name, label).items():
            if self._set_default(defaults, by_var, key, value):
                continue
            g = self._group_of(key)
            if any(v.variability == "constant" for v in g.variables):
                raise FmuError("a constant variable has no settable start value", block=name, fmu=label, parameter=key)
            self._start_settings.append((g, self._setting(key, value, g)))
        for g in self.parameter_groups:
            value = defaults[g.name]
            self.declare_parameter(g.name, value if g.width > 1 or len(g.variables) > 1 else value[0])
        self._runs = BlockRuns()
        self._last_key: list[Any] = [None, b""]  # the parameter mapping last keyed, and its key
        self.declare_run_resource(self._runs.open, self._runs.close)

    # ------------------------------------------------------------ helpers
    def _set_default(self, defaults: dict[str, Any], by_var: dict[str, VariableGroup], key: str, value: Any) -> bool:
        """Change the default of a real parameter (by group or element name); False if ``key`` is none."""
        if key in defaults:
            defaults[key] = self._values(key, value, defaults[key].size)
            return True
        g = by_var.get(key)
        if g is None or not g.is_numeric:
            return False
        if g.width != len(g.variables):
            raise FmuError("set an array parameter by its name", block=self.name, fmu=self.archive.label, parameter=key)
        defaults[g.name] = defaults[g.name].copy()
        defaults[g.name][g.variable_names.index(key)] = self._values(key, value, 1)[0]
        return True

    def _setting(self, key: str, value: Any, group: VariableGroup) -> Any:
        """A fixed setting's value in the form :meth:`FmuInstance.set_group` takes."""
        if group.kind == "string":
            values = [value] if isinstance(value, str) else value
            if not isinstance(values, (list, tuple)) or not all(isinstance(v, str) for v in values):
                raise ParameterError("a String variable of the FMU needs a str", block=self.name,
                                     fmu=self.archive.label, parameter=key, found=repr(value)[:80])
            return list(values)
        if group.kind == "binary":
            values = [value] if isinstance(value, (bytes, bytearray)) else value
            if not isinstance(values, (list, tuple)) or not all(isinstance(v, (bytes, bytearray)) for v in values):
                raise ParameterError("a Binary variable of the FMU needs bytes", block=self.name,
                                     fmu=self.archive.label, parameter=key, found=repr(value)[:80])
            return [bytes(v) for v in values]
        if not group.is_numeric:
            raise FmuError(
                f"blockrc cannot set a {group.type_name} variable", block=self.name, fmu=self.archive.label,
                parameter=key, variable=group.variable_names,
                expected="a Real, Integer, Boolean, Enumeration, String or Binary variable",
            )
        return self._values(key, value, group.width)

    def _group_of(self, key: str) -> VariableGroup:
        for g in self.input_groups + self.output_groups + self.parameter_groups + list(self._unsupported.values()):
            if g.name == key:
                return g
        if key in self._variables:
            v = self._variables[key]
            return VariableGroup(key, (v,), variable_width(v))
        elements = [v for n, v in self._variables.items() if n.startswith(key + "[")]
        if elements:
            for g in group_variables(elements, self.archive.label, "variable"):
                if g.name == identifier(key):
                    return g
        raise FmuError(
            "no such variable in the FMU", block=self.name, fmu=self.archive.label, parameter=key,
            hint="start_values takes variable names from modelDescription.xml or port/parameter names",
        )

    def _values(self, key: str, value: Any, width: int) -> np.ndarray:
        try:
            arr = np.asarray(value, dtype=float).reshape(-1)
        except (TypeError, ValueError) as exc:
            raise ParameterError(
                "an FMU parameter or start value must be numeric", block=self.name, fmu=self.archive.label,
                parameter=key, expected=f"{width} finite number(s)", found=repr(value)[:80],
            ) from exc
        if not np.isfinite(arr).all():
            raise ParameterError("an FMU parameter or start value must be finite", block=self.name,
                                 fmu=self.archive.label, parameter=key, found=arr.tolist()[:8])
        if arr.size == 1 and width > 1:
            arr = np.full(width, arr[0])
        if arr.size != width:
            raise FmuError("value has the wrong size", block=self.name, fmu=self.archive.label, parameter=key,
                           expected=f"{width} values", found=f"{arr.size} values")
        return arr

    # ------------------------------------------------------------ ports
    @property
    def unsupported_variables(self) -> dict[str, str]:
        """Inputs and outputs that are not signals: ``{variable name: FMI type}``."""
        return {v.name: g.type_name for g in self._unsupported.values() for v in g.variables}

    def _refuse_unsupported(self, name: str, direction: str) -> None:
        g = self._unsupported.get((direction, name)) or next(
            (g for (d, _), g in self._unsupported.items() if d == direction and name in g.variable_names), None)
        if g is None:
            return
        raise FmuError(
            f"the FMU's {direction} {g.variable_names[0]!r} is a {g.type_name} variable, which a blockrc signal cannot carry",
            block=self.name, fmu=self.archive.label, port=name, found=f"{g.type_name} {direction}",
            expected=f"a Real, Integer, Boolean or Enumeration {direction}",
            hint=("leave it unconnected: it keeps its start value (start_values={...} sets it)" if direction == "input"
                  else "leave it unconnected"),
        )

    def input(self, name: str) -> Any:
        """Reference to input port ``name``; a String, Binary or Clock input raises, naming it."""
        self._refuse_unsupported(name, "input")
        return super().input(name)

    def output(self, name: str) -> Any:
        """Reference to output port ``name``; a String, Binary or Clock output raises, naming it."""
        self._refuse_unsupported(name, "output")
        return super().output(name)

    def run_settings(self, p: Mapping[str, Any]) -> Settings:
        """Everything set before initialisation: fixed settings, start values, parameters ``p``."""
        out: Settings = list(self._fixed_settings) + list(self._start_settings)
        for g in self.parameter_groups:
            out.append((g, np.asarray(p[g.name], dtype=float).reshape(-1)))
        return out

    def new_instance(self) -> FmuInstance:
        return FmuInstance(self.archive, self.kind, self.name)

    def parameter_key(self, p: Mapping[str, Any]) -> bytes:
        """The values of the parameters ``p`` as one key (the same mapping object, as a
        run passes its callbacks, is keyed once)."""
        last = self._last_key
        if last[0] is p:
            return last[1]
        key = b"".join(np.asarray(p[k], dtype=float).tobytes() for k in sorted(p))
        if isinstance(p, MappingProxyType):  # read-only: its values cannot change under the key
            self._last_key = [p, key]
        return key

    def __deepcopy__(self, memo: dict[int, Any]) -> "FmuBlockBase":
        # The block is part of the immutable diagram: a deep copy of a diagram (or
        # of anything holding one) shares it. Its instance registry is keyed by
        # run, so sharing keeps one instance per run.
        return self

    def close(self) -> None:
        """Free every instance this block still holds (normally freed with their runs)."""
        self._runs.close_all()

    @property
    def open_instances(self) -> int:
        """Number of this block's FMU instances not yet freed."""
        return len(self._runs)

    def port_variables(self) -> dict[str, list[str]]:
        """Port and parameter names with the model variables behind them."""
        return {g.name: g.variable_names for g in self.input_groups + self.output_groups + self.parameter_groups}


def _mapping(value: Any, what: str, block: str, fmu: str) -> Mapping[str, Any]:
    """``value`` (``None`` for none) as a mapping of variable names, or a ParameterError."""
    if value is None:
        return {}
    if not isinstance(value, Mapping) or not all(isinstance(k, str) for k in value):
        raise ParameterError(f"{what} must map variable names to values", block=block, fmu=fmu, parameter=what,
                             expected="a dict such as {'x0': 1.0}", found=repr(value)[:80])
    return value


def feedthrough_ports(md: Any, output: VariableGroup, inputs: Sequence[VariableGroup]) -> tuple[str, ...]:
    """Input ports an output depends on directly (``ModelStructure``; none listed: all)."""
    unknowns = {u.variable.name: u for u in md.outputs}
    deps: set[str] = set()
    for v in output.variables:
        u = unknowns.get(v.name)
        if u is None or u.dependencies is None:
            return tuple(g.name for g in inputs)
        deps.update(d.name for d in u.dependencies)
    return tuple(g.name for g in inputs if deps & set(g.variable_names))


__all__ = ["FmuBlockBase", "feedthrough_ports"]
