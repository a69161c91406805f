"""An arm FMU as a drop-in for :class:`blockrc.robots.blocks.TwoLinkArm`."""

from __future__ import annotations

from typing import Any, Mapping, Optional, Union

import numpy as np

from ..framework.sample_time import TimeLike
from ..fmi.importing.archive import open_fmu
from ..fmi.importing.co_simulation import CoSimulationFmu
from ..fmi.importing.errors import FmuError
from ..fmi.importing.factory import fmu_block
from ..fmi.importing.model_exchange import ModelExchangeFmu
from ..fmi.importing.variables import PortMap, group_variables, variable_width

#: Default communication step of a Co-Simulation arm [s].
ARM_COMMUNICATION_PERIOD_S = 0.001


def arm_plant_from_fmu(
    path: Any, name: str = "arm", q0: Any = (0.0, 0.0), qd0: Any = (0.0, 0.0), *, kind: Optional[str] = None,
    communication_period_s: Optional[TimeLike] = None, parameters: Optional[Mapping[str, Any]] = None,
    port_map: Optional[PortMap] = None, build_from_sources: bool = False,
) -> Union[CoSimulationFmu, ModelExchangeFmu]:
    """The two-link arm from an FMU, with the ports of ``TwoLinkArm``.

    Ports
    -----
    tau : input, width 2 -- joint torques [N m]
    q : output, width 2 -- joint angles [rad] (no feedthrough)
    qd : output, width 2 -- joint velocities [rad/s] (no feedthrough)

    Parameters
    ----------
    path : str or Path
        An arm FMU (e.g. ``fmus/arm_cs_fmi2.fmu``) whose ports group into ``tau``,
        ``q`` and ``qd`` (``tau[1]``, ``tau[2]``, ... or FMI 3 arrays), or give
        ``port_map``.
    name : str
        Block name (``"arm"`` replaces the native arm of the paper's loops).
    q0, qd0 : array_like
        Initial joint angles and velocities, set as the start values of the
        FMU's states (the variables behind ``q`` and ``qd``).
    kind : {"me", "cs"}, optional
        Interface; default: the one the file name says (``_me_`` / ``_cs_``),
        else Co-Simulation when available.
    communication_period_s : float, optional
        Co-Simulation step [s]; default 1 ms.
    parameters : mapping, optional
        Arm parameters (``J``, ``d``, ``m``, ``lc``, ``l``, ``g0``) as the FMU names them.
    port_map, build_from_sources
        See :class:`~blockrc.fmi.importing.base.FmuBlockBase`.
    """
    archive = open_fmu(path)
    if kind is None:
        stem = archive.path.stem.lower()
        kind = "me" if "_me" in stem and "me" in archive.kinds else ("cs" if "cs" in archive.kinds else "me")
    x0 = np.concatenate([np.asarray(q0, float).reshape(-1), np.asarray(qd0, float).reshape(-1)])
    probe_kwargs: dict[str, Any] = {"parameters": parameters, "port_map": port_map, "build_from_sources": build_from_sources}
    if kind == "cs":
        probe_kwargs["communication_period_s"] = communication_period_s or ARM_COMMUNICATION_PERIOD_S
    block = fmu_block(name, archive, kind, **probe_kwargs)
    _check_ports(block)
    starts = _state_start_values(block, x0)
    return fmu_block(name, archive, kind, start_values=starts, **probe_kwargs)


def _check_ports(block: Any) -> None:
    widths_in = {g.name: g.width for g in block.input_groups}
    widths_out = {g.name: g.width for g in block.output_groups}
    if widths_in.get("tau") != 2 or widths_out.get("q") != 2 or widths_out.get("qd") != 2:
        raise FmuError(
            "the FMU does not have the arm's ports", block=block.name, fmu=block.archive.label,
            expected="input tau (2), outputs q (2) and qd (2)", found=f"inputs {widths_in}, outputs {widths_out}",
            hint="give port_map={'tau': [...], 'q': [...], 'qd': [...]} with the FMU's variable names",
        )


def _state_start_values(block: Any, x0: np.ndarray) -> dict[str, Any]:
    """Start values that put the arm FMU's state at ``x0 = (q1, q2, qd1, qd2)``.

    The state vector is found as the Model Exchange continuous states (the
    variables named by ``derivative`` attributes), or else as the continuous local
    variables with an exact start value (a Co-Simulation FMU): one group of 4, or
    groups of 4 values in all (blockrc's ``arm.q``, ``arm.qd``: scalars in FMI 2,
    arrays in FMI 3). Its order is ``TwoLinkArm``'s, checked against the
    ``ModelStructure`` where the outputs list their state dependencies.
    """
    md = block.archive.model_description
    states = [u.variable.derivative for u in md.derivatives if getattr(u.variable, "derivative", None) is not None]
    if not states:
        candidates = [
            v for v in md.modelVariables
            if v.causality == "local" and v.variability == "continuous" and v.initial in ("exact", "approx") and v.start is not None
        ]
        groups = group_variables(candidates, block.archive.label, "state")
        whole = [g for g in groups if g.width == 4]
        if len(whole) == 1:
            states = list(whole[0].variables)
        elif sum(g.width for g in groups) == 4:  # the state in named parts (blockrc's arm.q, arm.qd)
            states = [v for g in groups for v in g.variables]
        else:
            raise _no_state(block, f"found {len(whole)} candidate state vectors of 4 elements")
    if any(variable_width(s) > 1 for s in states):  # FMI 3 arrays, in model-description order
        if sum(variable_width(s) for s in states) != 4:
            raise _no_state(block, f"{sum(variable_width(s) for s in states)} continuous state values")
        out, at = {}, 0
        for s in states:
            w = variable_width(s)
            out[s.name] = x0[at:at + w] if w > 1 else float(x0[at])
            at += w
        return out
    if len(states) != 4:
        raise _no_state(block, f"{len(states)} continuous states")
    deps = {u.variable.name: u.dependencies for u in md.outputs}
    order = []
    for port in ("q", "qd"):
        group = next(g for g in block.output_groups if g.name == port)
        for v in group.variables:
            d = deps.get(v.name)
            if d and len(d) == 1 and any(d[0] is s for s in states):
                order.append(next(k for k, s in enumerate(states) if s is d[0]))
    if sorted(order) == [0, 1, 2, 3]:
        return {states[k].name: float(x0[i]) for i, k in enumerate(order)}
    return {s.name: float(x0[i]) for i, s in enumerate(states)}


def _no_state(block: Any, found: str) -> FmuError:
    return FmuError(
        "cannot tell which FMU variables are the arm's state (q, qd)", block=block.name, fmu=block.archive.label,
        found=found, hint="the arm FMU needs 4 continuous states (ME) or one 4-element local state vector with start values (CS)",
    )


__all__ = ["arm_plant_from_fmu", "ARM_COMMUNICATION_PERIOD_S"]
