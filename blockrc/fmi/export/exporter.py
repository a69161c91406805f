"""``export_fmu``: a built diagram to an FMU (FMI 2.0 / 3.0, Model Exchange, Co-Simulation or both)."""

from __future__ import annotations

import hashlib
import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Optional, Sequence, Union

from ...deprecation import no_other_keywords, renamed_keywords
from ...errors import FmuError, ParameterError
from ...framework import names
from ...framework.diagram import Diagram
from ...framework.layout import Layout
from ...framework.quantities import Quantity, as_quantity
from ...simulation.evaluation import FusedSystem
from ...simulation.options import SimulationOptions
from .arguments import check_export_arguments, output_path
from .build import compile_binary, write_tree, zip_tree
from ...simulation.start_up import max_interval_s
from .codegen import SolverSettings, dependencies, generate, start_values
from .continuous import continuous_part, fingerprint
from .model_description import DescriptionInfo, build_description, model_description
from .validation import ValidationSpec, validate_export
from .variables import FmuVariables, build_variables


@dataclass(frozen=True)
class ExportReport:
    """What an export produced and how it was checked.

    Attributes
    ----------
    path : Path
        The FMU written.
    identifier : str
        Model identifier (binary name, C prefix).
    fmi_version, fmi_type
        As exported (``fmi_type`` ``"me"``, ``"cs"`` or ``"both"``).
    rate_sets : int
        Number of generated event functions (sets of rates that hit together).
    delays : int
        Delayed reads carried by the C history.
    indicators : int
        Guard elements of the witnesses (the event indicators in Model Exchange).
    time_events : int
        Time events the blocks declare.
    checks : dict
        Validation results (name -> measured value or message); empty when
        ``validate=False``. For ``"both"`` the keys are prefixed ``me_`` / ``cs_``.
    warnings : tuple of str
        What the export could not decide (e.g. units where declarations disagree).
    """

    path: Path
    identifier: str
    fmi_version: int
    fmi_type: str
    rate_sets: int
    delays: int
    checks: dict[str, object] = field(default_factory=dict)
    warnings: tuple[str, ...] = ()
    indicators: int = 0
    time_events: int = 0

    @property
    def interfaces(self) -> tuple[str, ...]:
        """``("me",)``, ``("cs",)`` or ``("me", "cs")``."""
        return INTERFACES[self.fmi_type]


#: The interfaces of each ``fmi_type``.
INTERFACES = {"me": ("me",), "cs": ("cs",), "both": ("me", "cs")}


def export_fmu(
    diagram: Diagram,
    path: Union[str, Path],
    fmi_version: int = 2,
    fmi_type: str = "me",
    *,
    model_name: Optional[str] = None,
    parameters: Sequence[str] = (),
    units: Optional[Mapping[str, str]] = None,
    quantities: Optional[Mapping[str, Any]] = None,
    solver: Optional[SolverSettings] = None,
    options: Optional[SimulationOptions] = None,
    output_derivatives: bool = False,
    description: str = "",
    stop_time_s: float = 1.0,
    step_size_s: float = 1e-2,
    validate: bool = True,
    validation: Optional[ValidationSpec] = None,
    **deprecated: Any,
) -> ExportReport:
    """Export a diagram as an FMU, checked before it is written.

    The diagram's exported inputs become FMI inputs, its exported outputs FMI
    outputs, the listed block parameters tunable FMI parameters. The equations are
    CasADi's generated C of the fused diagram; the FMI functions, the scheduler
    (exact integer ticks, delay history) and the solvers are the shared C in
    ``blockrc/fmi/export/c``. The binary is built with gcc for Linux x86-64.
    State and time events of the blocks (witnesses, time events) follow blockrc's
    rules E1-E9: in Model Exchange the guards are the event indicators and the
    event iteration runs in ``fmiNewDiscreteStates`` / ``fmiUpdateDiscreteStates``;
    in Co-Simulation the embedded solver locates the crossings
    (docs/fmi-export.md, "Events in Model Exchange").

    Parameters
    ----------
    diagram : Diagram
        A built diagram whose blocks are all symbolic.
    path : str or Path
        The ``.fmu`` to write.
    fmi_version : {2, 3}
        FMI version.
    fmi_type : {"me", "cs", "both"}
        Model Exchange, Co-Simulation, or one FMU with both interfaces.
    model_name : str, optional
        ``modelName`` and (sanitised) model identifier; default the file stem.
    parameters : sequence of str
        Block parameters to expose, as ``"leaf/path.name"`` relative to the top
        diagram (e.g. ``"arm.J"``). Everything else is compiled in.
    units : mapping, optional
        Unit per port, parameter or state name (e.g. ``{"tau": "N.m", "J": "kg.m2"}``);
        blocks declare their own (``LeafBlock.quantities``) and units propagate
        along the wires (:mod:`blockrc.fmi.export.units`), so this is only needed
        where neither says.
    quantities : mapping, optional
        Per port, parameter or state name a
        :class:`~blockrc.framework.quantities.Quantity` (or a mapping with
        ``unit``, ``min``, ``max``, ``nominal``, ``description``): overrides what
        the blocks declare. Values outside ``min`` / ``max`` are refused by the FMU.
    solver : SolverSettings, optional
        The co-simulation solver (default DOPRI5, rtol 1e-10, atol 1e-12).
    options : SimulationOptions, optional
        Supplies ``nodes`` (history pieces and the nodes where crossings are
        checked), ``max_interval_s`` and the event constants (``event_tol_s``,
        ``max_event_iterations``, ``zeno_gap_s``, ``zeno_events``), as in blockrc.
    output_derivatives : bool
        Also generate d/dt of the outputs (FMI ``maxOutputDerivativeOrder=1``,
        ``fmi2GetRealOutputDerivatives`` / ``fmi3GetOutputDerivatives``).
    description : str
        Model description text.
    stop_time_s, step_size_s : float
        The DefaultExperiment [s] (``stop_time=`` and ``step_size=`` are their
        deprecated names).
    validate : bool
        Run the checks of :func:`blockrc.fmi.export.validation.validate_export`
        before writing (FMPy validation, a run through FMPy, comparison with
        blockrc). Default True.
    validation : ValidationSpec, optional
        What the comparison runs (default: from ``stop_time_s`` / ``step_size_s``).

    Returns
    -------
    ExportReport

    Raises
    ------
    ParameterError
        An argument has the wrong type or value, or ``path`` cannot be the FMU
        (it does not end in ``.fmu``, is a directory, or lies under a regular
        file); checked before anything is generated.
    FmuError
        If the diagram cannot be exported, gcc fails, or a check fails (the FMU
        is then not written).
    """
    renamed = renamed_keywords("export_fmu", deprecated, {"stop_time": "stop_time_s", "step_size": "step_size_s"})
    no_other_keywords("export_fmu", deprecated)
    stop_time_s = renamed.get("stop_time_s", stop_time_s)
    step_size_s = renamed.get("step_size_s", step_size_s)
    check_export_arguments(diagram, fmi_version, fmi_type, model_name, parameters, units, solver, options,
                           output_derivatives, description, stop_time_s, step_size_s, validate, validation)
    path = output_path(path)
    if quantities is not None and not isinstance(quantities, Mapping):
        raise ParameterError("quantities must map port names to quantities", parameter="quantities",
                             expected="a dict name -> Quantity", found=repr(quantities)[:80])
    interfaces = INTERFACES[fmi_type]
    options = options or SimulationOptions()
    solver = solver or SolverSettings()
    flat = diagram.flat
    bad = [leaf.path for leaf in flat.leaves if not leaf.block.symbolic]
    if bad:
        raise FmuError("only symbolic blocks can be exported (their equations become C)", block=bad[0],
                       found=f"non-symbolic blocks: {bad[:5]}", hint="write the block's callbacks with CasADi")
    layout = Layout(flat, options.nodes)
    if "me" in interfaces and layout.delays:
        slot = layout.delays[0]
        raise FmuError(
            "Model Exchange cannot carry delayed reads (the importer's solver owns the time steps)",
            block=flat.leaves[slot.leaf].path, found=f"{len(layout.delays)} delayed reads",
            hint="export as Co-Simulation only (fmi_type='cs')",
        )
    name = model_name or path.stem
    identifier = names.identifier(name, prefix="m_", squeeze=True)
    fused = FusedSystem(flat, layout)
    values = start_values(flat, layout)
    with_states = "me" in interfaces
    variables = build_variables(flat, layout, fmi_version, True, with_states, parameters,
                                _quantities(units, quantities), values.xc, values.p, with_indicators=with_states)
    max_interval = max_interval_s(layout, options)
    token = _token(name, fmi_version, fmi_type, variables, fingerprint(fused))
    gen = generate(identifier, token, flat, layout, fused, variables, values, solver, max_interval,
                   output_derivatives, interfaces, options)
    deps = dependencies(fused, layout, variables, with_states)
    info = DescriptionInfo(name, identifier, token, fmi_version, interfaces,
                           description or f"{diagram.name} (blockrc)", stop_time_s, step_size_s, solver.rtol,
                           output_derivatives, layout.nx, layout.n_witness if with_states else 0)
    with tempfile.TemporaryDirectory(prefix="blockrc_fmu_") as tmp:
        root = Path(tmp) / "fmu"
        write_tree(root, fmi_version, model_description(info, variables, deps),
                   build_description(identifier) if fmi_version == 3 else None,
                   {"model.c": gen.model_c, "model_equations.c": gen.equations_c})
        compile_binary(root, fmi_version, identifier)
        candidate = Path(tmp) / path.name
        zip_tree(root, candidate)
        checks: dict[str, object] = {}
        if validate:
            spec = validation if validation is not None else ValidationSpec(stop_time_s=stop_time_s, step_size_s=step_size_s)
            for kind in interfaces:
                found = validate_export(candidate, diagram, fmi_version, kind, spec, options,
                                        held_outputs=_held_outputs(fused, layout),
                                        deferred_events=not gen.eager_events,
                                        event_outputs=_event_outputs(fused, layout))
                checks.update(found if len(interfaces) == 1 else {f"{kind}_{k}": v for k, v in found.items()})
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            shutil.move(str(candidate), str(path))
        except OSError as exc:
            raise FmuError("the FMU could not be written", found=str(path),
                           reason=exc.strerror or str(exc)) from exc
    return ExportReport(path, identifier, fmi_version, fmi_type, len(gen.rate_sets), gen.n_delays, checks,
                        tuple(variables.warnings), layout.n_witness, layout.n_time_events)


def _quantities(units: Optional[Mapping[str, str]], quantities: Optional[Mapping[str, Any]]) -> dict[str, Quantity]:
    """``units=`` and ``quantities=`` as one mapping name -> Quantity (``quantities`` wins)."""
    out = {name: Quantity(unit=unit) for name, unit in (units or {}).items()}
    for name, value in (quantities or {}).items():
        out[name] = out.get(name, Quantity()).merged(as_quantity(value, f"quantities[{name!r}]"))
    return out


def _held_outputs(fused: FusedSystem, layout: Layout) -> frozenset[str]:
    """Exported outputs that depend on held values of periodic blocks (they change at events)."""
    import casadi as ca

    part = continuous_part(fused)
    if not part.held.numel():
        return frozenset()
    out = set()
    for name, sid in layout.flat.outputs.items():
        sl = layout.signal[sid]
        if sl.stop > sl.start and ca.jacobian_sparsity(part.signals[sl.start:sl.stop], part.held).nnz():
            out.add(name)
    return frozenset(out)


def _event_outputs(fused: FusedSystem, layout: Layout) -> frozenset[str]:
    """Exported outputs that can jump at a state or time event (all, when the diagram has any)."""
    return frozenset(layout.flat.outputs) if fused.has_events else frozenset()


def _token(name: str, fmi_version: int, fmi_type: str, variables: FmuVariables, equations: str) -> str:
    """A GUID-shaped instantiation token from the interface, start values and equations."""
    interface = [(v.name, v.kind, v.indices, v.start, v.quantity) for v in variables.variables]
    digest = hashlib.sha1(repr((name, fmi_version, fmi_type, interface, equations)).encode()).hexdigest()
    return "{" + f"{digest[:8]}-{digest[8:12]}-{digest[12:16]}-{digest[16:20]}-{digest[20:32]}" + "}"
