"""Exports of diagrams with state events (witnesses) and time events, both interfaces.

The bouncing ball (``models/bouncing_ball.py``: an impact witness with a reset and a
rest rule) and a time-event diagram (a step and a pulse train into a lag, sampled by
a zero-order hold) are exported as Model Exchange and Co-Simulation, FMI 2 and 3,
compiled with gcc and run through FMPy; impact times are compared with the closed
form and with blockrc, states with blockrc (docs/fmi-export.md, "Events in Model
Exchange" and "State and time events in Co-Simulation").
"""

from __future__ import annotations

import ctypes
import shutil
import subprocess
from pathlib import Path
from typing import Any, Optional

import fmpy
import numpy as np
import pytest
from fmpy import instantiate_fmu, read_model_description
from fmpy.validation import validate_fmu

from blockrc import DiagramBuilder, Sum, TransferFunction, simulate
from blockrc.blocks import Integrator, PulseTrain, Saturation, Step, ZeroOrderHold
from blockrc.model_file import load_model
from blockrc.fmi.export import ValidationSpec, export_fmu

ROOT = Path(__file__).resolve().parents[2]
BALL = dict(h0=1.0, e=0.8, g=9.81, rest_speed=0.01)
BALL_STOP_S = 6.0


def _ball(**changes: float):  # noqa: ANN202 - the bouncing ball diagram
    return load_model(ROOT / "models" / "bouncing_ball.py").build({**BALL, **changes})


def _closed_form_impacts(h0: float, e: float, g: float, rest_speed: float) -> np.ndarray:
    """Impact instants of the ball: free fall, v+ = -e v-, at rest once e |v-| < rest_speed."""
    t, v = np.sqrt(2 * h0 / g), np.sqrt(2 * h0 * g)
    times = [t]
    while e * v >= rest_speed:
        v *= e
        t += 2 * v / g
        times.append(t)
    return np.array(times)


def _timed():  # noqa: ANN202 - a step and a pulse train into a lag, sampled by a ZOH
    b = DiagramBuilder("timed")
    step = b.add(Step("step", 0.3, 0.0, 2.0))
    pulse = b.add(PulseTrain("pulse", 0.25, 0.1, 1.5, 0.05))
    add = b.add(Sum("add", "++", width=1))
    lag = b.add(TransferFunction("lag", [1.0], [0.2, 1.0]))
    zoh = b.add(ZeroOrderHold("zoh", 0.1))
    b.connect(step.output("y"), add.input("u0"))
    b.connect(pulse.output("y"), add.input("u1"))
    b.connect(add.output("y"), lag.input("u"))
    b.connect(lag.output("y"), zoh.input("u"))
    b.export_output(lag.output("y"), "y")
    b.export_output(add.output("y"), "u")
    b.export_output(zoh.output("y"), "ys")
    return b.build()


@pytest.fixture(scope="module")
def event_fmus(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Ball and timed diagram, ME and CS, FMI 2 and 3; each passes the export checks
    (FMPy validation, a run, the comparison with blockrc, CS state restore)."""
    out = tmp_path_factory.mktemp("state_events")
    paths = {}
    for model, build, stop in (("ball", _ball, 1.0), ("timed", _timed, 1.0)):
        for kind in ("me", "cs"):
            for version in (2, 3):
                name = f"{model}_{kind}_fmi{version}"
                paths[name] = out / f"{name}.fmu"
                report = export_fmu(build(), paths[name], version, kind, stop_time_s=stop, step_size_s=0.01)
                assert report.checks["fmpy_validate"] == "no problems"
                assert report.checks["max_scaled_error"] <= (1e-8 if kind == "me" else 1e-7)
    return paths


def _event_rows(t: np.ndarray) -> np.ndarray:
    """The instants FMPy records twice (before and after an event)."""
    return t[:-1][t[:-1] == t[1:]]


def _off_event(t: np.ndarray) -> np.ndarray:
    keep = np.ones(len(t), dtype=bool)
    keep[:-1] &= t[:-1] != t[1:]
    keep[1:] &= t[1:] != t[:-1]
    return keep


@pytest.mark.parametrize("version", [2, 3])
def test_bouncing_ball_in_model_exchange_impacts_at_the_closed_form_and_native_instants(
        event_fmus: dict[str, Path], version: int) -> None:
    native = simulate(_ball(), BALL_STOP_S, rtol=1e-12, atol=1e-14)
    native_impacts = np.array([float(e) for e in native.events if e.kind == "state"])
    res = fmpy.simulate_fmu(str(event_fmus[f"ball_me_fmi{version}"]), stop_time=BALL_STOP_S,
                            output_interval=0.01, relative_tolerance=1e-12)
    t = np.asarray(res["time"])
    impacts = _event_rows(t)
    closed = _closed_form_impacts(**BALL)
    assert len(impacts) == len(closed) == len(native_impacts) > 20
    assert np.max(np.abs(impacts - closed)) < 1e-8
    assert np.max(np.abs(impacts - native_impacts)) < 1e-8
    keep = _off_event(t)
    for name in ("h", "v"):
        ref = np.asarray(native.sample(name, t[keep])).reshape(-1)
        assert np.max(np.abs(np.asarray(res[name])[keep] - ref)) < 1e-6, name
    assert res["h"][-1] == 0.0 and res["v"][-1] == 0.0  # at rest after the last impact


@pytest.mark.parametrize("version", [2, 3])
def test_bouncing_ball_in_co_simulation_locates_the_impacts_like_blockrc(event_fmus: dict[str, Path],
                                                                         version: int) -> None:
    native = simulate(_ball(), BALL_STOP_S, rtol=1e-12, atol=1e-14)
    res = fmpy.simulate_fmu(str(event_fmus[f"ball_cs_fmi{version}"]), stop_time=BALL_STOP_S, output_interval=0.01)
    t = np.asarray(res["time"])
    for name in ("h", "v"):
        ref = np.asarray(native.sample(name, t)).reshape(-1)
        assert np.max(np.abs(np.asarray(res[name]) - ref)) < 1e-6, name
    t1 = np.sqrt(2 / 9.81)  # the first impact; at 0.46 s the ball flies up again
    assert abs(float(res["v"][np.argmin(np.abs(t - 0.46))]) - (0.8 * 9.81 * t1 - 9.81 * (0.46 - t1))) < 1e-8


@pytest.mark.parametrize("version", [2, 3])
def test_the_guards_are_event_indicators_in_the_model_description(event_fmus: dict[str, Path],
                                                                  version: int) -> None:
    path = event_fmus[f"ball_me_fmi{version}"]
    md = read_model_description(str(path))
    assert md.numberOfEventIndicators == 1
    variable = next(v for v in md.modelVariables if v.name == "ball.impact")
    assert variable.causality == "local" and variable.variability == "continuous"
    if version == 3:
        assert [u.variable.name for u in md.eventIndicators] == ["ball.impact"]
        assert md.modelExchange.needsCompletedIntegratorStep
    assert validate_fmu(str(path)) == []
    proc = subprocess.run([shutil.which("fmutool") or "fmutool", "-input", str(path), "-check"],
                          capture_output=True, text=True)
    assert proc.returncode == 0 and "No semantic error" in proc.stdout + proc.stderr, proc.stdout + proc.stderr


class _Importer:
    """A hand-driven ME instance: set time and states, step events, read the flags."""

    def __init__(self, path: Path, x0: Optional[list[float]] = None) -> None:
        self.md = read_model_description(str(path))
        self.v3 = self.md.fmiVersion.startswith("3")
        self.messages: list[str] = []

        def logger(*args: object) -> None:
            self.messages.append(" ".join(a.decode() if isinstance(a, bytes) else str(a) for a in args))

        self.fmu = instantiate_fmu(fmpy.extract(str(path)), self.md, fmi_type="ModelExchange", logger=logger)
        if x0 is not None:  # the start values of the states, before initialisation
            vrs = [v.valueReference for v in self.md.modelVariables if v.name.startswith("ball.x")]
            (self.fmu.setFloat64 if self.v3 else self.fmu.setReal)(vrs, x0)
        if self.v3:
            self.fmu.enterInitializationMode(startTime=0.0)
        else:
            self.fmu.setupExperiment(startTime=0.0)
            self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self.update()
        self.fmu.enterContinuousTimeMode()
        self.nx = self.md.numberOfContinuousStates

    def update(self) -> tuple[bool, bool]:
        """One event update: (terminate, valuesOfContinuousStatesChanged)."""
        _, terminate, _, values, _, _ = self.fmu.updateDiscreteStates() if self.v3 else self.fmu.newDiscreteStates()
        return bool(terminate), bool(values)

    def step_to(self, t: float, x: list[float]) -> bool:
        """An accepted integrator step to (t, x); whether the FMU asks for event mode."""
        self.fmu.setTime(t)
        self.fmu.setContinuousStates((ctypes.c_double * self.nx)(*x), self.nx)
        return bool(self.fmu.completedIntegratorStep()[0])

    def event(self) -> tuple[bool, bool]:
        self.fmu.enterEventMode()
        out = self.update()
        self.fmu.enterContinuousTimeMode()
        return out

    def states(self) -> list[float]:
        buf = (ctypes.c_double * self.nx)()
        self.fmu.getContinuousStates(buf, self.nx)
        return list(buf)


@pytest.mark.parametrize("version", [2, 3])
def test_an_impact_resets_at_the_located_instant_and_says_the_states_changed(event_fmus: dict[str, Path],
                                                                            version: int) -> None:
    fmu = _Importer(event_fmus[f"ball_me_fmi{version}"])
    assert not fmu.step_to(0.4, [0.2, -3.9])  # still above the floor
    assert fmu.step_to(0.45, [-1e-9, -4.4])  # fell through it: an event is due
    assert fmu.event() == (False, True)
    assert fmu.states() == [0.0, pytest.approx(0.8 * 4.4, abs=1e-15)]
    assert fmu.event() == (False, False)  # nothing more happens at that instant


@pytest.mark.parametrize("version", [2, 3])
def test_rising_through_the_floor_is_no_impact(event_fmus: dict[str, Path], version: int) -> None:
    """The witness watches falling crossings: from below, rising through zero only moves its sign on."""
    fmu = _Importer(event_fmus[f"ball_me_fmi{version}"], x0=[-0.5, 3.0])
    assert not fmu.step_to(0.1, [-0.2, 2.0])
    assert not fmu.step_to(0.2, [0.1, 1.0])  # rising: no event is due
    assert fmu.event() == (False, False) and fmu.states() == [0.1, 1.0]
    assert fmu.step_to(0.3, [-0.1, -1.0])  # falling from above: an impact
    assert fmu.event() == (False, True) and fmu.states() == [0.0, pytest.approx(0.8)]


@pytest.mark.parametrize("version", [2, 3])
def test_accumulating_impacts_terminate_the_run_with_a_warning(tmp_path: Path, version: int) -> None:
    """Without the rest rule, impacts 1e-10 s apart: after 20 the FMU ends the run (rule E6)."""
    path = tmp_path / "zeno.fmu"
    export_fmu(_ball(rest_speed=0.0), path, version, "me", validate=False)
    fmu = _Importer(path)
    ends = []
    for k in range(25):
        fmu.step_to(0.45 + 1e-10 * k, [-1e-15, -1.0])
        ends.append(fmu.event()[0])
    assert ends.index(True) == 20 and all(ends[20:])
    assert any("state events accumulate" in m and "bouncing_ball/ball:impact" in m for m in fmu.messages)


def _timed_native_events(stop_s: float) -> tuple[Any, np.ndarray]:
    native = simulate(_timed(), stop_s, rtol=1e-12, atol=1e-14)
    return native, np.unique([float(e) for e in native.events if 0.0 < float(e) <= stop_s])


@pytest.mark.parametrize("version", [2, 3])
def test_time_events_land_on_the_announced_instants_in_model_exchange(event_fmus: dict[str, Path],
                                                                      version: int) -> None:
    stop = 1.0
    native, instants = _timed_native_events(stop)
    res = fmpy.simulate_fmu(str(event_fmus[f"timed_me_fmi{version}"]), stop_time=stop, output_interval=0.01,
                            relative_tolerance=1e-12)
    t = np.asarray(res["time"])
    # the step at 0.3, the pulse edges 0.05 + 0.25 k (+ 0.1) and the ZOH ticks 0.1 k; FMPy
    # stops on its output grid where that is within rounding of nextEventTime (0.15 for
    # 0.15000000000000002): one instant for the FMU too
    rows = _event_rows(t)
    assert len(rows) == len(instants) and np.max(np.abs(rows - instants)) <= 1e-12
    assert {0.05, 0.3, 0.4}.issubset(set(np.round(instants, 12)))
    keep = _off_event(t)
    for name in ("y", "u", "ys"):
        ref = np.asarray(native.sample(name, t[keep])).reshape(-1)
        assert np.max(np.abs(np.asarray(res[name])[keep] - ref)) < 1e-6, name
    jump = int(np.flatnonzero(t == 0.3)[0])  # before / after the step and the pulse edge together
    assert res["u"][jump] == pytest.approx(0.0) and res["u"][jump + 1] == pytest.approx(3.5)


@pytest.mark.parametrize("version", [2, 3])
def test_time_events_in_co_simulation_match_native(event_fmus: dict[str, Path], version: int) -> None:
    native, _ = _timed_native_events(1.0)
    res = fmpy.simulate_fmu(str(event_fmus[f"timed_cs_fmi{version}"]), stop_time=1.0, output_interval=0.01)
    t = np.asarray(res["time"])
    ref = np.asarray(native.sample("y", t)).reshape(-1)
    assert np.max(np.abs(np.asarray(res["y"]) - ref)) < 1e-6


@pytest.mark.parametrize(("version", "kind"), [(3, "me"), (2, "cs")])
def test_relay_oscillator_switches_at_the_closed_form_half_period(tmp_path: Path, version: int, kind: str) -> None:
    """Two witnesses (switch on rising, off falling) set the relay's mode: tau ln((1 + h) / (1 - h))."""
    path = tmp_path / "relay.fmu"
    diagram = load_model(ROOT / "models" / "relay_oscillator.py").build({"tau": 0.5, "hysteresis": 0.2})
    report = export_fmu(diagram, path, version, kind, stop_time_s=3.0, step_size_s=0.01)
    assert report.checks["max_scaled_error"] <= 1e-8
    if kind == "me":
        res = fmpy.simulate_fmu(str(path), stop_time=3.0, output_interval=0.01, relative_tolerance=1e-12)
        t, u = np.asarray(res["time"]), np.asarray(res["u"])
        switches = t[1:][np.diff(u) != 0]
        # y = 1 - exp(-t / tau) reaches h first, then half periods follow
        expected = -0.5 * np.log(0.8) + 0.5 * np.log(1.2 / 0.8) * np.arange(20)
        expected = expected[expected < 3.0]
        assert len(switches) == len(expected) > 10
        assert np.max(np.abs(switches - expected)) < 1e-9


@pytest.mark.parametrize(("version", "kind"), [(2, "me"), (3, "cs")])
def test_limited_integrator_and_saturation_under_inputs_match_native(tmp_path: Path, version: int,
                                                                     kind: str) -> None:
    """Limits of an integrator and the corners of a saturation, driven by an FMI input (the
    export's own comparison with blockrc under a staircase input)."""
    b = DiagramBuilder("limited")
    integ = b.add(Integrator("int", [0.0], lower=-0.5, upper=0.7))
    sat = b.add(Saturation("sat", -0.3, 0.3))
    b.connect(integ.output("y"), sat.input("u"))
    b.export_input(integ.input("u"), "u")
    b.export_output(integ.output("y"), "y")
    b.export_output(sat.output("y"), "ys")
    spec = ValidationSpec(stop_time_s=3.0, step_size_s=0.01, input_period_s=0.37, amplitude=2.0)
    report = export_fmu(b.build(), tmp_path / "limited.fmu", version, kind, validation=spec)
    assert report.checks["max_scaled_error"] <= (1e-8 if kind == "me" else 1e-7)
    # the integrator's upper, lower, release_upper, release_lower; the saturation's upper, lower
    indicators = read_model_description(str(tmp_path / "limited.fmu")).numberOfEventIndicators
    assert indicators == (6 if kind == "me" else 0)
