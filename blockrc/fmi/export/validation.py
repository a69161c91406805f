"""Checks every export passes before it is written.

1. ``fmpy.validation.validate_fmu`` reports no problem (schema, names, model
   structure, start values, units).
2. The binary loads and runs through ``fmpy.simulate_fmu``.
3. Its outputs equal blockrc's simulation of the same diagram under the same
   inputs: a staircase ``u_j(t) = amplitude * sin(0.9 k + 1.7 j)`` on
   ``[k T_u, (k + 1) T_u)`` for input element j. Model Exchange runs under
   FMPy's CVODES at ``relative_tolerance=1e-12`` (error bound ``me_tolerance``);
   Co-Simulation is stepped by FMPy's FMU classes at ``step_size_s`` with the
   inputs set at every communication point (bound ``cs_tolerance``, the embedded
   solver's accuracy). Errors are relative to ``max(1, max |y|)``.
4. Co-Simulation: the FMU state saved mid-run and restored reproduces the same
   step exactly (``fmiGetFMUState`` / ``fmiSetFMUState``), and a serialized copy
   too, also restored into a freshly instantiated, never initialised instance.
"""

from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Optional

import numpy as np

from ...blocks import SequenceSource
from ...deprecation import no_other_keywords, renamed_keywords, warn_deprecated
from ...errors import FmuError
from ...framework.diagram import Diagram, DiagramBuilder
from ...simulation.options import SimulationOptions
from ...simulation.simulator import simulate
from ...simulation.start_up import INSTANT_TOLERANCE


@dataclass(frozen=True, init=False)
class ValidationSpec:
    """What the comparison with blockrc runs.

    Parameters
    ----------
    stop_time_s : float
        Length of the comparison run [s].
    step_size_s : float
        Output interval (ME) and communication step (CS) [s].
    input_period_s : float, optional
        Hold time of the staircase inputs [s]; default ``10 * step_size_s``.
    amplitude : float
        Amplitude of the staircase inputs.
    me_tolerance, cs_tolerance : float
        Bounds of the scaled output error.

    The names without ``_s`` (``stop_time``, ``step_size``, ``input_period``) are
    deprecated: they still work for one release, with a ``DeprecationWarning``.
    """

    stop_time_s: float = 1.0
    step_size_s: float = 1e-2
    input_period_s: Optional[float] = None
    amplitude: float = 1.0
    me_tolerance: float = 1e-8
    cs_tolerance: float = 1e-7

    def __init__(
        self, stop_time_s: float = 1.0, step_size_s: float = 1e-2, input_period_s: Optional[float] = None,
        amplitude: float = 1.0, me_tolerance: float = 1e-8, cs_tolerance: float = 1e-7, **deprecated: Any,
    ) -> None:
        renamed = renamed_keywords("ValidationSpec", deprecated, _RENAMED)
        no_other_keywords("ValidationSpec", deprecated)
        values = dict(stop_time_s=stop_time_s, step_size_s=step_size_s, input_period_s=input_period_s,
                      amplitude=amplitude, me_tolerance=me_tolerance, cs_tolerance=cs_tolerance)
        values.update(renamed)
        for name, value in values.items():
            object.__setattr__(self, name, value)

    @property
    def hold(self) -> float:
        return self.input_period_s if self.input_period_s is not None else 10 * self.step_size_s

    @property
    def stop_time(self) -> float:
        """Deprecated name of :attr:`stop_time_s`."""
        warn_deprecated("ValidationSpec.stop_time", "ValidationSpec.stop_time_s")
        return self.stop_time_s

    @property
    def step_size(self) -> float:
        """Deprecated name of :attr:`step_size_s`."""
        warn_deprecated("ValidationSpec.step_size", "ValidationSpec.step_size_s")
        return self.step_size_s


#: Deprecated keywords of :class:`ValidationSpec` and their new names.
_RENAMED = {"stop_time": "stop_time_s", "step_size": "step_size_s", "input_period": "input_period_s"}


def staircase(spec: ValidationSpec, width: int) -> np.ndarray:
    """Values (width, N) of the validation staircase, N holds covering the run."""
    n = int(np.ceil(spec.stop_time_s / spec.hold - 1e-9)) + 2
    k = np.arange(n)[None, :]
    j = np.arange(width)[:, None]
    return spec.amplitude * np.sin(0.9 * k + 1.7 * j)


def native_run(diagram: Diagram, spec: ValidationSpec, options: SimulationOptions) -> Any:
    """blockrc's own run of ``diagram`` under the staircase inputs (rtol 1e-12,
    intervals no longer than ``step_size_s``)."""
    flat = diagram.flat
    b = DiagramBuilder(f"{diagram.name}_validation")
    model = b.add(diagram)
    for name, ext in flat.external_inputs.items():
        src = b.add(SequenceSource(f"input_{name}", staircase(spec, ext.width), spec.hold, cyclic=False))
        b.connect(src.output("y"), model.input(name))
    for name in flat.outputs:
        b.export_output(model.output(name), name)
    # short intervals: the reference is sampled through its per-interval polynomials
    longest = min(options.max_interval_s or spec.step_size_s, spec.step_size_s)
    return simulate(b.build(), spec.stop_time_s, options=options.with_(rtol=1e-12, atol=1e-14, max_interval_s=longest))


def _outputs(md: Any) -> list[Any]:
    return [v for v in md.modelVariables if v.causality == "output"]


def _inputs(md: Any) -> list[Any]:
    return [v for v in md.modelVariables if v.causality == "input"]


def _size(v: Any) -> int:
    """Number of scalar values of a model variable (an FMI 3 array counts all)."""
    return int(np.prod(v.shape)) if getattr(v, "shape", None) else 1


def _elements(v: Any) -> tuple[str, list[int]]:
    """Port name and element indices of a variable: ``"tau[2]"`` -> ("tau", [1]);
    an FMI 3 array ``"tau"`` of 2 -> ("tau", [0, 1]); ``"y"`` -> ("y", [0])."""
    name = v.name
    if name.endswith("]") and "[" in name:
        base, _, idx = name[:-1].rpartition("[")
        return base, [int(idx.split(",")[0]) - 1]
    return name, list(range(_size(v)))


def _scaled_error(fmu_values: np.ndarray, native_values: np.ndarray) -> float:
    if not (np.all(np.isfinite(fmu_values)) and np.all(np.isfinite(native_values))):
        return float("inf")
    scale = max(1.0, float(np.max(np.abs(native_values)))) if native_values.size else 1.0
    return float(np.max(np.abs(fmu_values - native_values))) / scale if native_values.size else 0.0


def _input_table(md: Any, spec: ValidationSpec, widths: dict[str, int]) -> Optional[np.ndarray]:
    inputs = _inputs(md)
    if not inputs:
        return None
    values = {name: staircase(spec, w) for name, w in widths.items()}
    n = values[next(iter(values))].shape[1] if values else 0
    rows = []
    for k in range(n):
        t0 = k * spec.hold
        for t in (t0, min((k + 1) * spec.hold, spec.stop_time_s + spec.hold)):
            row: list[Any] = [t]
            for v in inputs:
                base, idx = _elements(v)
                row.append(values[base][idx, k] if v.shape else values[base][idx[0], k])
            rows.append(tuple(row))
    dtype = [("time", np.float64)] + [(v.name, np.float64, tuple(v.shape)) if v.shape else (v.name, np.float64)
                                      for v in inputs]
    return np.array(rows, dtype=dtype)


#: How far to the side of an event instant [s, scaled by max(1, |t|)] blockrc's result is
#: read for the rows an importer records just before and just after it.
EVENT_SIDE_S = 1e-10


def _event_sides(times: np.ndarray, end: float) -> np.ndarray:
    """Where to read blockrc's result for rows an importer recorded at events.

    Rows closer together than :data:`EVENT_SIDE_S` are one instant (an importer may
    record an event twice, or an empty event a rounding error after a real one):
    its first row shows the values before it, read that far before; the others the
    values after it, read that far after its last row. Other rows are read as they are.
    """
    out = times.copy()
    side = EVENT_SIDE_S * np.maximum(1.0, np.abs(times))
    start = 0
    for i in range(1, len(times) + 1):
        if i < len(times) and times[i] - times[i - 1] <= side[i]:
            continue
        if i - start > 1:  # rows start .. i-1 are one instant
            out[start] = times[start] - side[start]
            out[start + 1:i] = min(times[i - 1] + side[i - 1], end)
        start = i
    return out


def _compare(result_times: np.ndarray, fmu_columns: dict[str, tuple[Any, np.ndarray]], native: Any,
             before_events: frozenset[str] = frozenset(), pre_event_rows: Optional[np.ndarray] = None,
             event_outputs: frozenset[str] = frozenset(), after_events: frozenset[str] = frozenset()) -> float:
    """Largest scaled error of the FMU's outputs against blockrc's dense output.

    Outputs in ``before_events`` are compared with blockrc's value just before
    the instant (a held value changes at an event) on the rows ``pre_event_rows``
    (default: every row after the first). Outputs in ``event_outputs`` (they jump
    at state or time events, whose instants the importer locates) are compared
    with blockrc's value just before the instant on its first row and just after
    it on the others (:func:`_event_sides`; Model Exchange, ``pre_event_rows``
    given). Outputs in ``after_events`` show the values after the events at
    their time and at the instants within rounding of it (co-simulation moves a
    communication point onto an event instant that close): they are compared
    with blockrc's value just after that window.
    """
    worst = 0.0
    end = float(np.asarray(native.time)[-1]) if len(native.time) else 0.0
    for variable, column in fmu_columns.values():
        base, idx = _elements(variable)
        times = np.asarray(result_times, dtype=float).copy()
        values = np.asarray(column, dtype=float).reshape(len(times), -1)
        if base in event_outputs and pre_event_rows is not None:
            times = _event_sides(times, end)
        elif base in after_events:
            times = np.minimum(times + INSTANT_TOLERANCE * np.maximum(1.0, np.abs(times)), end)
        elif base in before_events:
            rows = pre_event_rows if pre_event_rows is not None else times > 0
            if pre_event_rows is None:
                times, values, rows = times[rows], values[rows], np.ones(int(rows.sum()), dtype=bool)
            times[rows] -= 1e-9 * np.maximum(1.0, times[rows])
        ref = np.asarray(native.sample(base, times)).reshape(len(times), -1)[:, idx]
        worst = max(worst, _scaled_error(values, ref))
    return worst


def run_me(fmu: Path, md: Any, spec: ValidationSpec, widths: dict[str, int]) -> Any:
    """FMPy ``simulate_fmu`` (CVODES, rtol 1e-12) of an ME FMU under the staircase."""
    import fmpy

    return fmpy.simulate_fmu(
        str(fmu), fmi_type="ModelExchange", stop_time=spec.stop_time_s, output_interval=spec.step_size_s,
        relative_tolerance=1e-12, input=_input_table(md, spec, widths), output=[v.name for v in _outputs(md)],
    )


class _Slave:
    """The few calls the CS check needs, over FMPy's FMU2Slave / FMU3Slave."""

    def __init__(self, fmu: Path, md: Any, unzipdir: str, initialize: bool = True) -> None:
        from fmpy import instantiate_fmu

        self.v3 = md.fmiVersion.startswith("3")
        self.sizes = {v.valueReference: _size(v) for v in md.modelVariables}
        self.fmu = instantiate_fmu(unzipdir, md, fmi_type="CoSimulation")
        if not initialize:
            return
        if self.v3:
            self.fmu.enterInitializationMode(startTime=0.0)
        else:
            self.fmu.setupExperiment(startTime=0.0)
            self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def set(self, vrs: list[int], values: list[float]) -> None:
        (self.fmu.setFloat64 if self.v3 else self.fmu.setReal)(vrs, values)

    def get(self, vrs: list[int]) -> list[float]:
        if self.v3:
            return list(self.fmu.getFloat64(vrs, sum(self.sizes[vr] for vr in vrs)))
        return list(self.fmu.getReal(vrs))

    def step(self, t: float, h: float) -> None:
        self.fmu.doStep(t, h)

    def get_state(self) -> Any:
        return self.fmu.getFMUState() if self.v3 else self.fmu.getFMUstate()

    def set_state(self, state: Any) -> None:
        (self.fmu.setFMUState if self.v3 else self.fmu.setFMUstate)(state)

    def serialize(self, state: Any) -> bytes:
        return self.fmu.serializeFMUState(state) if self.v3 else self.fmu.serializeFMUstate(state)

    def deserialize(self, data: bytes) -> Any:
        return self.fmu.deserializeFMUState(data) if self.v3 else self.fmu.deSerializeFMUstate(data)

    def free_state(self, state: Any) -> None:
        (self.fmu.freeFMUState if self.v3 else self.fmu.freeFMUstate)(state)

    def close(self) -> None:
        self.fmu.terminate()
        self.fmu.freeInstance()


def run_cs(
    fmu: Path, md: Any, spec: ValidationSpec, widths: dict[str, int], check_state: bool = True
) -> tuple[np.ndarray, dict[str, tuple[Any, np.ndarray]], bool]:
    """Step a CS FMU at ``step_size_s`` with the staircase inputs.

    With ``check_state``, the middle step is run four times: as is, from a saved
    FMU state, from a serialized-and-restored copy, and in a fresh instance that
    deserialises the copy; the third result says whether all gave the same
    outputs, bit for bit.
    """
    from fmpy import extract

    inputs, outputs = _inputs(md), _outputs(md)
    values = {name: staircase(spec, w) for name, w in widths.items()}
    unzipdir = extract(str(fmu))
    try:
        slave = _Slave(fmu, md, unzipdir)
        n = int(round(spec.stop_time_s / spec.step_size_s))
        out_vrs = [v.valueReference for v in outputs]
        in_vrs = [v.valueReference for v in inputs]
        times, rows = [], []
        restored_ok = True

        def set_inputs(t: float) -> None:
            if in_vrs:
                j = int(np.floor(t / spec.hold + 1e-9))
                slave.set(in_vrs, [float(values[base][i, j]) for base, idx in map(_elements, inputs) for i in idx])

        for k in range(n + 1):
            t = k * spec.step_size_s
            set_inputs(t)  # outputs at t see the inputs at t (feedthrough)
            times.append(t)
            rows.append(slave.get(out_vrs))
            if k == n:
                break
            if k == n // 2 and check_state:
                state = slave.get_state()
                blob = slave.serialize(state)
                slave.step(t, spec.step_size_s)
                first = slave.get(out_vrs)
                slave.set_state(state)
                slave.step(t, spec.step_size_s)
                second = slave.get(out_vrs)
                copy = slave.deserialize(blob)
                slave.set_state(copy)
                slave.step(t, spec.step_size_s)
                third = slave.get(out_vrs)
                fresh = _Slave(fmu, md, unzipdir, initialize=False)
                fresh_state = fresh.deserialize(blob)
                fresh.set_state(fresh_state)
                fresh.step(t, spec.step_size_s)
                fourth = fresh.get(out_vrs)
                fresh.free_state(fresh_state)
                fresh.close()
                restored_ok = first == second == third == fourth
                slave.free_state(state)
                slave.free_state(copy)
            else:
                slave.step(t, spec.step_size_s)
        slave.close()
    finally:
        shutil.rmtree(unzipdir, ignore_errors=True)
    data = np.array(rows)
    columns, at = {}, 0
    for v in outputs:
        columns[v.name] = (v, data[:, at:at + _size(v)])
        at += _size(v)
    return np.array(times), columns, restored_ok


def validate_export(
    fmu: Path, diagram: Diagram, fmi_version: int, fmi_type: str, spec: ValidationSpec, options: SimulationOptions,
    held_outputs: frozenset[str] = frozenset(), deferred_events: bool = False,
    event_outputs: frozenset[str] = frozenset(),
) -> dict[str, object]:
    """Run the checks of this module on ``fmu``; raise :class:`FmuError` on the first failure.

    ``held_outputs`` are the outputs that change at events. Model Exchange: on the
    first of two rows FMPy records at an event they are compared with blockrc's
    value just before it. Co-Simulation with ``deferred_events`` (the events at a
    communication point read inputs, so they are processed at the start of the
    next step): they are compared with blockrc's value just before each point.
    ``event_outputs`` are the outputs that jump at state or time events: in Model
    Exchange the first of the rows FMPy records at an event instant is compared
    with blockrc's value just before it, the others with the value just after.
    """
    import fmpy
    from fmpy.validation import validate_fmu

    checks: dict[str, object] = {}
    problems = validate_fmu(str(fmu))
    if problems:
        raise FmuError("the exported FMU does not validate (fmpy.validation)", block=diagram.name,
                       found="; ".join(problems)[:1000])
    checks["fmpy_validate"] = "no problems"
    md = fmpy.read_model_description(str(fmu))
    flat = diagram.flat
    widths = {name: ext.width for name, ext in flat.external_inputs.items()}
    try:
        smoke = fmpy.simulate_fmu(str(fmu), fmi_type="ModelExchange" if fmi_type == "me" else "CoSimulation",
                                  stop_time=spec.stop_time_s, output_interval=spec.step_size_s,
                                  input=_input_table(md, spec, widths))
    except Exception as exc:  # noqa: BLE001 - any failure of the binary is reported with the FMU
        raise FmuError("the exported FMU does not run in fmpy.simulate_fmu", block=diagram.name,
                       found=f"{type(exc).__name__}: {exc}") from exc
    checks["fmpy_simulate_rows"] = len(smoke)
    native = native_run(diagram, spec, options)
    if fmi_type == "me":
        res = run_me(fmu, md, spec, widths)
        times = res["time"]
        # FMPy records an event as two rows (or more, if another event follows at the
        # same instant): the first shows the values before it
        pre_event = np.zeros(len(times), dtype=bool)
        pre_event[:-1] = times[:-1] == times[1:]
        pre_event[1:] &= times[1:] != times[:-1]
        err = _compare(times, {v.name: (v, res[v.name]) for v in _outputs(md)}, native, held_outputs, pre_event,
                       event_outputs)
        bound = spec.me_tolerance
    else:
        times, columns, restored = run_cs(fmu, md, spec, widths)
        if not restored:
            raise FmuError("restoring a saved FMU state does not reproduce the step", block=diagram.name,
                           found="different outputs after fmiSetFMUState")
        checks["state_restore"] = "exact"
        if deferred_events:
            err = _compare(times, columns, native, held_outputs | event_outputs)
        else:
            err = _compare(times, columns, native, after_events=event_outputs)
        bound = spec.cs_tolerance
    checks["max_scaled_error"] = err
    if not err <= bound:
        raise FmuError("the FMU's outputs differ from blockrc's simulation", block=diagram.name,
                       expected=f"scaled error <= {bound:g}", found=f"{err:.3g}",
                       hint="tighten the solver (SolverSettings) or check the model")
    return checks


__all__ = ["ValidationSpec", "validate_export", "native_run", "staircase"]
