"""Model Exchange exports of sampled-data diagrams: time events, event iteration, the flags.

A zero-order hold inside a continuous loop and a periodic controller, exported
as Model Exchange, run in FMPy and in a small importer of our own that
re-initialises its multistep solver only when the FMU says
``valuesOfContinuousStatesChanged`` (docs/fmi-export.md, "Events in Model Exchange").
"""

from __future__ import annotations

import ctypes
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy import instantiate_fmu, read_model_description

from blockrc import DiagramBuilder, Gain, Sum, TransferFunction, ZeroOrderHold, simulate
from blockrc.model_file import load_model
from blockrc.fmi.export import ValidationSpec, export_fmu

ROOT = Path(__file__).resolve().parents[2]
STOP_S = 1.0
#: The multirate demo's sample instants in [0, 1]: control every 0.1 s, monitor at 0.05 + 0.25 k.
CONTROL_TICKS = [round(0.1 * k, 10) for k in range(11)]
MONITOR_ONLY_TICKS = [0.05, 0.55]  # 0.3 and 0.8 hit together with the control task


def _demo():  # noqa: ANN202 - the multirate demo diagram
    return load_model(ROOT / "models" / "demo_multirate.py").build({})


def _sampled_input_loop():  # noqa: ANN202
    """r (an input) - y sampled by a ZOH every 0.1 s, a gain, a first-order plant."""
    b = DiagramBuilder("sampled_loop")
    err = b.add(Sum("error", "+-", width=1))
    zoh = b.add(ZeroOrderHold("zoh", 0.1))
    gain = b.add(Gain("kp", 1.5))
    plant = b.add(TransferFunction("plant", [2.0], [0.5, 1.0]))
    b.connect(err.output("y"), zoh.input("u"))
    b.connect(zoh.output("y"), gain.input("u"))
    b.connect(gain.output("y"), plant.input("u"))
    b.connect(plant.output("y"), err.input("u1"))
    b.export_input(err.input("u0"), "r")
    b.export_output(plant.output("y"), "y")
    b.export_output(gain.output("y"), "u")
    return b.build()


@pytest.fixture(scope="module")
def demo_fmus(tmp_path_factory: pytest.TempPathFactory) -> dict[int, Path]:
    """The demo as Model Exchange FMI 2 and 3, each checked against blockrc on export (1e-8)."""
    out = tmp_path_factory.mktemp("events")
    paths = {}
    for version in (2, 3):
        paths[version] = out / f"demo_me_fmi{version}.fmu"
        report = export_fmu(_demo(), paths[version], version, "me", stop_time_s=STOP_S, step_size_s=0.01)
        assert report.checks["max_scaled_error"] <= 1e-8
    return paths


def _start(path: Path):  # noqa: ANN202
    md = read_model_description(str(path))
    fmu = instantiate_fmu(fmpy.extract(str(path)), md, fmi_type="ModelExchange")
    v3 = md.fmiVersion.startswith("3")
    if v3:
        fmu.enterInitializationMode(startTime=0.0)
    else:
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    return fmu, md, v3


def _event_update(fmu, v3: bool) -> tuple[bool, bool, bool, float]:  # noqa: ANN001
    """One event iteration: (need another, values changed, nominals changed, next event time)."""
    need, _, nominals, values, defined, nxt = fmu.updateDiscreteStates() if v3 else fmu.newDiscreteStates()
    assert defined
    return bool(need), bool(values), bool(nominals), float(nxt)


@pytest.mark.parametrize("version", [2, 3])
def test_time_events_at_every_sample_tick_with_the_flags_of_what_jumps(demo_fmus: dict[int, Path],
                                                                       version: int) -> None:
    """nextEventTime walks the exact ticks; the derivative jumps (flag set) at control
    ticks only: a monitor-only tick changes no input of the plant."""
    fmu, md, v3 = _start(demo_fmus[version])
    nx = md.numberOfContinuousStates
    x = (ctypes.c_double * nx)()
    seen = []
    t = 0.0
    while t <= STOP_S + 1e-12:
        fmu.setTime(t)
        need, values, nominals, nxt = _event_update(fmu, v3)
        assert not need and not nominals  # time events only: one iteration settles the instant
        seen.append((round(t, 10), values))
        if not v3:
            fmu.enterContinuousTimeMode()
        else:
            fmu.enterContinuousTimeMode()
        fmu.getContinuousStates(x, nx)  # (a real importer would integrate here)
        t = nxt
        fmu.enterEventMode()
    ticks = sorted(set(CONTROL_TICKS) | {0.05, 0.3, 0.55, 0.8})
    assert [s for s, _ in seen] == ticks
    flags = dict(seen)
    assert all(flags[t] for t in CONTROL_TICKS)
    assert not any(flags[t] for t in MONITOR_ONLY_TICKS)
    fmu.terminate()
    fmu.freeInstance()


def _ab4_importer(path: Path, restart_on_flag: bool, h: float = 1e-3) -> tuple[np.ndarray, np.ndarray]:
    """Adams-Bashforth 4 between events (RK4 start-up), landing on every event; the
    derivative history is kept across an event unless the FMU reports that the
    continuous states changed. Returns the event times and y there."""
    fmu, md, v3 = _start(path)
    nx = md.numberOfContinuousStates
    vr_y = next(v.valueReference for v in md.modelVariables if v.name == "y")
    get = (lambda: fmu.getFloat64([vr_y])[0]) if v3 else (lambda: fmu.getReal([vr_y])[0])
    xbuf, dbuf = (ctypes.c_double * nx)(), (ctypes.c_double * nx)()

    def f(t: float, x: np.ndarray) -> np.ndarray:
        fmu.setTime(t)
        fmu.setContinuousStates((ctypes.c_double * nx)(*x), nx)
        (fmu.getContinuousStateDerivatives if v3 else fmu.getDerivatives)(dbuf, nx)
        return np.array(dbuf)

    _, _, _, nxt = _event_update(fmu, v3)
    fmu.enterContinuousTimeMode()
    fmu.getContinuousStates(xbuf, nx)
    x, t, history = np.array(xbuf), 0.0, []
    times, ys = [0.0], [get()]
    while nxt <= STOP_S + 1e-12:
        n = max(1, int(round((nxt - t) / h)))
        for k in range(n):
            t_end = nxt if k == n - 1 else t + (nxt - t) / (n - k)
            dt = t_end - t
            if len(history) < 3:  # start-up: classical RK4, recording f at the step start
                k1 = f(t, x)
                k2 = f(t + dt / 2, x + dt / 2 * k1)
                k3 = f(t + dt / 2, x + dt / 2 * k2)
                k4 = f(t + dt, x + dt * k3)
                history.append(k1)
                x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            else:
                history.append(f(t, x))
                f0, f1, f2, f3 = history[-1], history[-2], history[-3], history[-4]
                x = x + dt / 24 * (55 * f0 - 59 * f1 + 37 * f2 - 9 * f3)
                history = history[-4:]
            t = t_end
        fmu.setTime(nxt)
        fmu.setContinuousStates((ctypes.c_double * nx)(*x), nx)
        fmu.completedIntegratorStep()
        fmu.enterEventMode()
        _, values, _, nxt_new = _event_update(fmu, v3)
        fmu.enterContinuousTimeMode()
        if values and restart_on_flag:
            fmu.getContinuousStates(xbuf, nx)
            x, history = np.array(xbuf), []
        times.append(t)
        ys.append(get())
        nxt = nxt_new
    fmu.terminate()
    fmu.freeInstance()
    return np.array(times), np.array(ys)


@pytest.mark.parametrize("version", [2, 3])
def test_an_importer_that_restarts_only_on_the_flag_gets_the_native_result(demo_fmus: dict[int, Path],
                                                                          version: int) -> None:
    native = simulate(_demo(), STOP_S, rtol=1e-12, atol=1e-14)
    times, y = _ab4_importer(demo_fmus[version], restart_on_flag=True)
    reference = np.asarray(native.sample("y", times)).reshape(-1)
    assert np.max(np.abs(y - reference)) < 1e-6
    # the flag matters: a solver that keeps its history across the jumps is off by far more
    _, y_stale = _ab4_importer(demo_fmus[version], restart_on_flag=False)
    assert np.max(np.abs(y_stale - reference)) > 1e-4


def test_sampled_input_inside_the_loop_matches_native_in_fmpy(tmp_path: Path) -> None:
    """The ZOH samples r - y (r an FMI input, set by FMPy in event mode); FMPy's
    CVODES run equals blockrc's, also at the jumps of u."""
    diagram = _sampled_input_loop()
    path = tmp_path / "sampled_loop.fmu"
    spec = ValidationSpec(stop_time_s=2.0, step_size_s=0.01, amplitude=0.8)
    report = export_fmu(diagram, path, 2, "me", validation=spec, stop_time_s=2.0, step_size_s=0.01)
    assert report.checks["max_scaled_error"] <= 1e-8
    r = np.array([(0.0, 1.0), (0.7, 1.0), (0.7, -0.5), (2.0, -0.5)], dtype=[("time", float), ("r", float)])
    res = fmpy.simulate_fmu(str(path), stop_time=2.0, output_interval=0.05, input=r, relative_tolerance=1e-12)
    from blockrc import DiagramBuilder as Builder
    from blockrc.blocks import SequenceSource

    b = Builder("native")
    model = b.add(diagram)
    src = b.add(SequenceSource("r", np.array([[1.0, -0.5]]), 0.7, cyclic=False))
    b.connect(src.output("y"), model.input("r"))
    b.export_output(model.output("y"), "y")
    native = simulate(b.build(), 2.0, rtol=1e-12, atol=1e-14)
    t = np.asarray(res["time"])
    keep = np.r_[t[1:] != t[:-1], True]  # after an event: FMPy's second row
    ref = np.asarray(native.sample("y", t[keep])).reshape(-1)
    assert np.max(np.abs(np.asarray(res["y"])[keep] - ref)) < 1e-6
    assert np.max(np.abs(ref - ref[0])) > 0.1


def test_events_are_logged_with_debug_logging(demo_fmus: dict[int, Path]) -> None:
    messages: list[str] = []

    def logger(*args: object) -> None:
        messages.append(" ".join(a.decode() if isinstance(a, bytes) else str(a) for a in args))

    fmpy.simulate_fmu(str(demo_fmus[2]), stop_time=0.2, output_interval=0.05, debug_logging=True, logger=logger)
    ticks = [m for m in messages if "fmi2NewDiscreteStates: sample tick at t = " in m]
    assert any("t = 0.10000000000000001 s, the state derivative jumps" in m for m in ticks), messages
    assert any("t = 0.050000000000000003 s" in m and "jumps" not in m for m in ticks), ticks
    quiet: list[str] = []
    fmpy.simulate_fmu(str(demo_fmus[2]), stop_time=0.2, output_interval=0.05,
                      logger=lambda *a: quiet.append(str(a)))
    assert quiet == []


def test_skipping_a_time_event_is_a_logged_warning(demo_fmus: dict[int, Path]) -> None:
    messages: list[str] = []

    def logger(*args: object) -> None:
        messages.append(" ".join(a.decode() if isinstance(a, bytes) else str(a) for a in args))

    md = read_model_description(str(demo_fmus[2]))
    fmu = instantiate_fmu(fmpy.extract(str(demo_fmus[2])), md, fmi_type="ModelExchange", logger=logger)
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    fmu.newDiscreteStates()
    fmu.enterContinuousTimeMode()
    fmu.setTime(0.07)  # past the event at 0.05
    fmu.completedIntegratorStep()  # fmi2Warning: FMPy does not raise
    assert any("stepped to t = 0.070000000000000007 s over the time event at 0.050000000000000003 s" in m
               for m in messages), messages
    fmu.freeInstance()
