"""State and time events against closed forms, on the compiled and interpreted paths."""

import sys
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from blockrc import (
    DeadZone, DiagramBuilder, HitCrossing, Integrator, LeafBlock, PulseTrain, Relay, Saturation, Sign,
    Simulator, SimulationOptions, Sine, Step, simulate,
)
from blockrc.errors import EventError, ZenoError

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "models"))
import bouncing_ball  # noqa: E402
import relay_oscillator  # noqa: E402

TIGHT = dict(rtol=1e-12, atol=1e-14)
PATHS = ["compiled", "interpreted"]
G, H0, E = 9.81, 1.0, 0.8


def impact_times(n, h0=H0, e=E, g=G):
    """Closed form: t1 = sqrt(2 h0 / g), then flights of 2 e^k v1 / g."""
    v = np.sqrt(2 * g * h0)
    times = [np.sqrt(2 * h0 / g)]
    for _ in range(n - 1):
        v *= e
        times.append(times[-1] + 2 * v / g)
    return np.array(times)


def state_events(result, name=None):
    return np.array([float(e) for e in result.events if e.kind == "state" and (name is None or e.name == name)])


class CountingBall(LeafBlock):
    """Bouncing ball whose callbacks count their Python calls."""

    calls = 0

    def __init__(self, name):
        super().__init__(name)
        self.declare_continuous_state([H0, 0.0], self._f)
        self.declare_output("h", lambda t, x, u, p: x.continuous[0], depends_on=())
        self.declare_witness("impact", self._g, "falling", reset=lambda t, x, u, p: ca.vertcat(0, -E * x.continuous[1]))

    @classmethod
    def _f(cls, t, x, u, p):
        cls.calls += 1
        return ca.vertcat(x.continuous[1], -G)

    @classmethod
    def _g(cls, t, x, u, p):
        cls.calls += 1
        return x.continuous[0]


@pytest.mark.parametrize("path", PATHS)
def test_bouncing_ball_first_ten_impacts_equal_the_closed_form(path):
    r = simulate(bouncing_ball.build(rest_speed=0.0), 3.7, engine=path, **TIGHT)
    impacts = state_events(r, "impact")
    assert len(impacts) >= 10
    assert np.max(np.abs(impacts[:10] - impact_times(10))) < 1e-9
    # the recorded samples at an impact: just before (v < 0) and just after (v > 0)
    k = np.flatnonzero(r.time == impacts[0])
    assert len(k) == 2 and r["v"][k[0], 0] < 0 < r["v"][k[1], 0]
    assert np.isclose(r["v"][k[1], 0], -E * r["v"][k[0], 0], rtol=1e-12)


def test_compiled_events_call_no_python_per_integrator_step():
    b = DiagramBuilder("top")
    ball = b.add(CountingBall("ball"))
    b.export_output(ball.output("h"), "h")
    d = b.build()
    sim = Simulator(d, options=SimulationOptions(engine="compiled", **TIGHT))
    sim.advance_to(0.3)  # builds the fused functions: the callbacks are traced here
    traced = CountingBall.calls
    sim.advance_to(3.0)
    assert len(state_events(sim.result)) == 6
    assert sim.engine.integrator_stats()["nsteps"] > 5
    assert CountingBall.calls == traced


@pytest.mark.parametrize("path", PATHS)
def test_ball_comes_to_rest_below_the_rest_speed(path):
    r = simulate(bouncing_ball.build(rest_speed=0.5), 6.0, engine=path)
    impacts = state_events(r)
    # rests at the first impact whose rebound e |v| is below 0.5 m/s
    v = np.sqrt(2 * G * H0) * E ** np.arange(20)
    n = int(np.argmax(E * v < 0.5)) + 1
    assert len(impacts) == n
    assert np.max(np.abs(impacts - impact_times(n))) < 1e-7
    assert np.all(r["h"][r.time > impacts[-1] + 1e-9] == 0.0)


@pytest.mark.timeout(120)  # a hang fails; the wall time is measured by `python -m benchmarks events`
@pytest.mark.parametrize("path", PATHS)
def test_zeno_ball_ends_with_a_named_error_at_the_accumulation_point(path):
    with pytest.raises(ZenoError, match=r"(?s)accumulate.*time: 4\.06") as info:
        simulate(bouncing_ball.build(rest_speed=0.0), 10.0, engine=path)
    t_inf = impact_times(1)[0] + 2 * np.sqrt(2 * G * H0) / G * E / (1 - E)
    assert abs(info.value.partial_result.time[-1] - t_inf) < 1e-3
    assert len(state_events(info.value.partial_result)) > 20


@pytest.mark.parametrize("path", PATHS)
def test_relay_oscillator_switches_at_the_closed_form(path):
    tau, h = 0.5, 0.2
    r = simulate(relay_oscillator.build(tau, h), 2.0, engine=path, **TIGHT)
    first = -tau * np.log(1 - h)
    half = tau * np.log((1 + h) / (1 - h))
    switches = state_events(r)
    expected = first + half * np.arange(len(switches))
    assert len(switches) >= 8
    assert np.max(np.abs(switches - expected)) < 1e-9
    names = [e.name for e in r.events if e.kind == "state"]
    assert names[:3] == ["switch_off", "switch_on", "switch_off"]


def sine_into(block, omega=1.0):
    b = DiagramBuilder("top")
    src = b.add(Sine("src", 1.0, omega=omega))
    blk = b.add(block)
    b.connect(src.output("y"), blk.input("u"))
    return b.build()


@pytest.mark.parametrize("path", PATHS)
def test_limited_integrator_corners_equal_the_closed_form(path):
    # x' = sin t, x(0) = 0, limits [-0.2, 1.5]: x = 1 - cos t up to 1.5 at 2 pi / 3, held until sin turns
    # negative at pi, then x = 0.5 - cos t down to -0.2 at 2 pi - acos(0.7), held until 2 pi, then
    # x = 0.8 - cos t up to 1.5 again at 2 pi + acos(-0.7)
    d = sine_into(Integrator("x", 0.0, lower=-0.2, upper=1.5))
    r = simulate(d, 9.0, engine=path, **TIGHT)
    got = [(e.name, float(e)) for e in r.events if e.kind == "state"]
    expected = [("upper", 2 * np.pi / 3), ("release_upper", np.pi), ("lower", 2 * np.pi - np.arccos(0.7)),
                ("release_lower", 2 * np.pi), ("upper", 2 * np.pi + np.arccos(-0.7))]
    assert [n for n, _ in got] == [n for n, _ in expected]
    assert max(abs(a - b) for (_, a), (_, b) in zip(got, expected)) < 1e-9
    t, x = r.time, r["x.y"].ravel()
    held = (t > 2 * np.pi / 3 + 1e-6) & (t < np.pi - 1e-6)
    assert held.any() and np.all(np.abs(x[held] - 1.5) < 1e-12)  # no windup
    down = (t > np.pi) & (t < 2 * np.pi - np.arccos(0.7))
    assert np.max(np.abs(x[down] - (0.5 - np.cos(t[down])))) < 1e-9


@pytest.mark.parametrize("path", PATHS)
def test_saturation_and_dead_zone_corners_are_located(path):
    d = sine_into(Saturation("sat", -0.5, 0.5))
    r = simulate(d, 4.0, engine=path, **TIGHT)
    corners = state_events(r)
    expected = np.sort(np.concatenate([np.arcsin(0.5) + np.array([0, 2 * np.pi / 3]),
                                       np.pi + np.arcsin(0.5) + np.array([0, 2 * np.pi / 3])]))
    expected = expected[expected < 4.0]
    assert len(corners) == len(expected) and np.max(np.abs(corners - expected)) < 1e-9
    d = sine_into(DeadZone("dz", -0.25, 0.25))
    r = simulate(d, 1.0, engine=path, **TIGHT)
    assert abs(state_events(r)[0] - np.arcsin(0.25)) < 1e-9


@pytest.mark.parametrize("path", PATHS)
def test_reset_integrator_and_hit_crossing(path):
    b = DiagramBuilder("top")
    one = b.add(Step("one", 0.0, final=1.0))
    s = b.add(Sine("s", 1.0, omega=2 * np.pi))
    i = b.add(Integrator("i", 0.0, reset="rising"))
    hc = b.add(HitCrossing("hc", 0.0, "both"))
    b.connect(one.output("y"), i.input("u"))
    b.connect(s.output("y"), i.input("reset"))
    b.connect(s.output("y"), hc.input("u"))
    r = simulate(b.build(), 2.2, engine=path, **TIGHT)
    resets = state_events(r, "reset")
    assert np.max(np.abs(resets - [1.0, 2.0])) < 1e-9  # sin(2 pi t) rises through 0 at t = 1, 2
    assert abs(r.sample("i.y", [2.2])[0, 0] - 0.2) < 1e-9
    assert r.sample("hc.count", [2.2])[0, 0] == 4  # crossings at 0.5, 1, 1.5, 2


@pytest.mark.parametrize("path", PATHS)
def test_sign_chattering_ends_in_zeno_error(path):
    b = DiagramBuilder("top")
    x = b.add(Integrator("x", 1.0))
    sg = b.add(Sign("sign"))
    from blockrc import Gain

    neg = b.add(Gain("neg", -1.0))
    b.connect(x.output("y"), sg.input("u"))
    b.connect(sg.output("y"), neg.input("u"))
    b.connect(neg.output("y"), x.input("u"))
    with pytest.raises(ZenoError, match=r"(?s)time: 1\.0") as info:
        simulate(b.build(), 3.0, engine=path)
    assert abs(info.value.partial_result.time[-1] - 1.0) < 1e-6


@pytest.mark.parametrize("path", PATHS)
def test_pulse_train_edges_land_exactly(path):
    b = DiagramBuilder("top")
    p = b.add(PulseTrain("p", 0.3, 0.1, 2.0, delay_s=0.05))
    i = b.add(Integrator("i"))
    b.connect(p.output("y"), i.input("u"))
    r = simulate(b.build(), 1.0, engine=path, **TIGHT)
    edges = [float(e) for e in r.events if e.kind == "time"]
    expected = [0.05 + (n // 2) * 0.3 + (n % 2) * 0.1 for n in range(7)]
    assert edges == expected
    assert abs(r["i.y"][-1, 0] - 2.0 * (3 * 0.1 + 0.05)) < 1e-12  # three pulses and half of the fourth


def test_time_event_that_does_not_advance_is_a_named_error():
    class Stuck(LeafBlock):
        def __init__(self, name):
            super().__init__(name)
            self.declare_output("y", lambda t, x, u, p: ca.DM(0.0), depends_on=())
            self.declare_time_event("tick", lambda t, x, p: ca.DM(0.5))

    b = DiagramBuilder("top")
    b.add(Stuck("stuck"))
    with pytest.raises(EventError, match=r"(?s)does not advance.*block: top/stuck.*time: 0.5"):
        simulate(b.build(), 1.0)


def test_rk4_whole_run_refuses_events_clearly():
    from blockrc.errors import SimulationError

    with pytest.raises(SimulationError, match=r"(?s)cannot place events.*bouncing_ball/ball"):
        simulate(bouncing_ball.build(), 1.0, whole_run=True, step_s=1e-3)
