"""Co-Simulation timing: the first instant, direct feedthrough, input interpolation, FMU-requested ends."""

from __future__ import annotations

import gc
import importlib.util
from pathlib import Path

import fmpy
import numpy as np
import pytest

from blockrc import Constant, DiagramBuilder, Gain, Sine, simulate
from blockrc.errors import AlgebraicLoopError, FmuError, SimulationTerminated, SimulationWarning
from blockrc.fmi.importing import fmu_block, live_instances
from blockrc.framework.block import BlockState
from test_fixtures import ball_height  # the closed form, beside the fixture tests

ROOT = Path(__file__).resolve().parents[2]
VERSIONS = (2, 3)
T, K = 0.5, 2.0  # the feedthrough fixture: x' = (u - x) / T, y = x + K u


def open_loop(block, source):
    b = DiagramBuilder("open")
    s = b.add(source)
    p = b.add(block)
    b.connect(s.output("y"), p.input(p.input_names[0]))
    b.export_output(p.output(p.output_names[0]), "y")
    return b.build()


def at(result, name, t):
    return np.asarray(result.sample(name, t)).reshape(-1)


def held_lag(u, h):
    """x_k of the fixture's exact step with u_k held over each step, x_0 = 0."""
    x = np.zeros(len(u))
    for k in range(len(u) - 1):
        x[k + 1] = u[k] + (x[k] - u[k]) * np.exp(-h / T)
    return x


# ---------------------------------------------------------------- the first instant
@pytest.mark.parametrize("version", VERSIONS)
def test_outputs_over_the_first_step_equal_fmpys(model_fmus, version):
    """u = 0.25 from t = 0: FMPy initialises with it and shows y = K u = 0.5 over [0, h);
    so does the block (a throwaway instance with the start input u = 0 showed 0)."""
    h = 0.01
    path = model_fmus[f"feedthrough_fmi{version}"]
    result = simulate(open_loop(fmu_block("plant", path, "cs", communication_period_s=h), Constant("u", 0.25)), 0.1)
    table = np.array([(0.0, 0.25), (1.0, 0.25)], dtype=[("time", float), ("u", float)])
    reference = fmpy.simulate_fmu(str(path), stop_time=0.1, output_interval=h, input=table)
    for t in (0.0, 0.25 * h, 0.5 * h, 0.99 * h):
        assert at(result, "y", t)[0] == reference["y"][0] == 0.5
    for k, t in enumerate(reference["time"]):
        np.testing.assert_allclose(at(result, "y", t), reference["y"][k], rtol=0, atol=1e-14)


@pytest.fixture(scope="module")
def rc_controller_fmu(tmp_path_factory):
    path = ROOT / "fmus" / "rc_controller_cs_fmi2.fmu"
    if path.is_file():
        return path
    from blockrc.fmi.export.exporter import export_fmu

    spec = importlib.util.spec_from_file_location("recipe_rc_controller", ROOT / "fmus" / "rc_controller.py")
    recipe = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(recipe)
    path = tmp_path_factory.mktemp("rc") / "rc_controller_cs_fmi2.fmu"
    export_fmu(recipe.build(), path, 2, "cs", validate=False, **recipe.FMU_EXPORT)
    return path


def test_blockrcs_own_controller_fmu_starts_like_fmpy(rc_controller_fmu):
    """The exported repetitive controller (tau feeds through q, qd): first step as in FMPy."""
    q, qd = [0.1, -0.2], [0.3, 0.05]
    b = DiagramBuilder("rc")
    cq, cqd = b.add(Constant("q", q)), b.add(Constant("qd", qd))
    p = b.add(fmu_block("rc", rc_controller_fmu, "cs", communication_period_s=0.01))
    assert p.outputs[0].depends_on == (0, 1)
    b.connect(cq.output("y"), p.input("q"))
    b.connect(cqd.output("y"), p.input("qd"))
    b.export_output(p.output("tau"), "tau")
    result = simulate(b.build(), 0.03)
    names = [("time", float), ("q[1]", float), ("q[2]", float), ("qd[1]", float), ("qd[2]", float)]
    table = np.array([(0.0, *q, *qd), (1.0, *q, *qd)], dtype=names)
    reference = fmpy.simulate_fmu(str(rc_controller_fmu), stop_time=0.03, output_interval=0.01, input=table,
                                  output=["tau[1]", "tau[2]"])
    for k, t in enumerate(reference["time"]):
        expected = [reference["tau[1]"][k], reference["tau[2]"][k]]
        np.testing.assert_allclose(at(result, "tau", t), expected, rtol=1e-12, atol=1e-12)
        if t + 0.005 < 0.03:
            np.testing.assert_allclose(at(result, "tau", t + 0.005), expected, rtol=1e-12, atol=1e-12)  # held


# ---------------------------------------------------------------- feedthrough
@pytest.mark.parametrize("version", VERSIONS)
def test_feedthrough_outputs_see_the_inputs_of_their_instant(model_fmus, version):
    """At every hit y_k = x_k + K u(t_k): the inputs are set before the output is read."""
    h = 0.05
    block = fmu_block("plant", model_fmus[f"feedthrough_fmi{version}"], "cs", communication_period_s=h)
    assert block.outputs[0].depends_on == (0,)
    result = simulate(open_loop(block, Sine("u", amplitude=1.0, frequency_hz=0.5)), 2.0)
    t = h * np.arange(41)
    u = np.sin(2 * np.pi * 0.5 * t)
    expected = held_lag(u, h) + K * u
    got = np.array([at(result, "y", tk)[0] for tk in t])
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)


@pytest.mark.parametrize("version", VERSIONS)
def test_without_feedthrough_outputs_are_those_after_the_step(model_fmus, version):
    """direct_feedthrough=False: y_k = x_k + K u_{k-1} (FMPy's recorded samples), y_0 with the start input."""
    h = 0.05
    block = fmu_block("plant", model_fmus[f"feedthrough_fmi{version}"], "cs", communication_period_s=h,
                      direct_feedthrough=False)
    assert block.outputs[0].depends_on == ()
    result = simulate(open_loop(block, Sine("u", amplitude=1.0, frequency_hz=0.5)), 2.0)
    t = h * np.arange(41)
    u = np.sin(2 * np.pi * 0.5 * t)
    expected = held_lag(u, h) + K * np.concatenate([[0.0], u[:-1]])
    got = np.array([at(result, "y", tk)[0] for tk in t])
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12)


def test_a_loop_through_a_feedthrough_output_is_an_algebraic_loop(model_fmus):
    def loop(**options):
        b = DiagramBuilder("loop")
        p = b.add(fmu_block("plant", model_fmus["feedthrough_fmi2"], "cs", communication_period_s=0.05, **options))
        g = b.add(Gain("g", -0.5))
        b.connect(p.output("y"), g.input("u"))
        b.connect(g.output("y"), p.input("u"))
        b.export_output(p.output("y"), "y")
        return b.build()

    with pytest.raises(AlgebraicLoopError):
        loop()
    result = simulate(loop(direct_feedthrough=False), 0.5)  # the one-step delay breaks it
    assert np.all(np.isfinite(result["y"]))


# ---------------------------------------------------------------- input interpolation
def _sine_response(t, amplitude=1.0, omega=np.pi):
    """Exact y of the fixture for u = A sin(w t), x(0) = 0."""
    wt = omega * T
    x = amplitude / (1 + wt**2) * (np.sin(omega * t) - wt * np.cos(omega * t) + wt * np.exp(-t / T))
    return x + K * amplitude * np.sin(omega * t)


def _interpolation_error(model_fmus, h, interpolate):
    block = fmu_block("plant", model_fmus["feedthrough_fmi2"], "cs", communication_period_s=h,
                      interpolate_inputs=interpolate)
    result = simulate(open_loop(block, Sine("u", amplitude=1.0, frequency_hz=0.5)), 2.0)
    t = np.arange(0.0, 2.0 + h / 2, h)
    got = np.array([at(result, "y", tk)[0] for tk in t])
    return float(np.max(np.abs(got - _sine_response(t))))


def test_input_interpolation_makes_the_communication_error_second_order(model_fmus):
    held = [_interpolation_error(model_fmus, h, False) for h in (0.04, 0.02)]
    extrapolated = [_interpolation_error(model_fmus, h, True) for h in (0.04, 0.02)]
    assert 1.7 < held[0] / held[1] < 2.3, held  # first order
    assert 3.3 < extrapolated[0] / extrapolated[1] < 4.7, extrapolated  # second order
    assert extrapolated[1] < held[1] / 5, (held, extrapolated)


def test_input_interpolation_needs_an_fmu_that_can(model_fmus, fmus):
    for path in (model_fmus["feedthrough_fmi3"], fmus["lag_fmi2"]):
        with pytest.raises(FmuError, match="cannot interpolate its inputs"):
            fmu_block("plant", path, "cs", communication_period_s=0.1, interpolate_inputs=True)


# ---------------------------------------------------------------- the FMU ends the run
@pytest.mark.parametrize("version", VERSIONS)
def test_an_fmu_that_asks_to_end_raises_simulation_terminated_with_its_time(model_fmus, version):
    """The block's side of an FMU-requested end: the step that reaches t_stop keeps its
    outputs; the hit at t_stop warns and raises SimulationTerminated(time = t_stop)."""
    block = fmu_block("clock", model_fmus[f"terminate_fmi{version}"], "cs", communication_period_s=0.1)
    states = []
    with pytest.warns(SimulationWarning, match=r"asked to end the simulation at t = 0\.5 s"):
        with pytest.raises(SimulationTerminated) as info:
            xd, p = block.initial_discrete_state, block.parameters
            for k in range(11):
                xd = block.update_callback(k * 0.1, BlockState(np.zeros(0), xd), (), p)
                states.append(xd)
    assert info.value.time == 0.5 and info.value.context["fmu"] == f"terminate_fmi{version}.fmu"
    assert len(states) == 5 and states[-1][0] < 0  # the step to 0.5 ended the instance ...
    assert states[-1][1] == pytest.approx(0.5, abs=1e-12)  # ... and its outputs at 0.5 are kept
    gc.collect()
    assert block.open_instances == 0 and live_instances() == 0


def test_an_fmu_that_stops_inside_a_step_ends_the_run_at_once(model_fmus):
    block = fmu_block("clock", model_fmus["terminate_fmi2"], "cs", communication_period_s=0.1,
                      parameters={"t_stop": 0.45})
    with pytest.warns(SimulationWarning), pytest.raises(SimulationTerminated) as info:
        xd, p = block.initial_discrete_state, block.parameters
        for k in range(11):
            xd = block.update_callback(k * 0.1, BlockState(np.zeros(0), xd), (), p)
    assert info.value.time == pytest.approx(0.45, abs=1e-12)  # fmi2LastSuccessfulTime, inside [0.4, 0.5]
    assert block.open_instances == 0


@pytest.mark.parametrize("version", VERSIONS)
def test_a_terminating_fmu_ends_the_run_at_its_time_with_a_result_and_a_warning(model_fmus, version):
    block = fmu_block("clock", model_fmus[f"terminate_fmi{version}"], "cs", communication_period_s=0.01)
    b = DiagramBuilder("ends")
    p = b.add(block)
    b.export_output(p.output("x"), "x")
    with pytest.warns(SimulationWarning, match="asked to end the simulation"):
        result = simulate(b.build(), 1.0)
    assert result.time[-1] == 0.5
    assert at(result, "x", 0.5)[0] == pytest.approx(0.5, abs=1e-12)
    assert at(result, "x", 0.25)[0] == pytest.approx(0.25, abs=1e-12)



@pytest.mark.parametrize("version", VERSIONS)
def test_a_terminating_fmu_inside_an_integration_interval_ends_the_run_there(model_fmus, version):
    """With a continuous part that does not read the FMU, its hits fall inside integration
    intervals (docs/semantics.md S10); the request to end still ends the run at its time."""
    from blockrc import Integrator, Simulator

    b = DiagramBuilder("ends")
    p = b.add(fmu_block("clock", model_fmus[f"terminate_fmi{version}"], "cs", communication_period_s=0.01))
    c = b.add(Constant("one", 1.0))
    i = b.add(Integrator("ramp"))
    b.connect(c.output("y"), i.input("u"))
    b.export_output(p.output("x"), "x")
    b.export_output(i.output("y"), "ramp")
    sim = Simulator(b.build())
    with pytest.warns(SimulationWarning, match="asked to end the simulation"):
        result = sim.advance_to(20.0)
    assert sim.unread_rates  # the FMU's hits were inside intervals
    assert result.time[-1] == 0.5
    assert at(result, "x", 0.5)[0] == pytest.approx(0.5, abs=1e-12)
    assert at(result, "x", 0.25)[0] == pytest.approx(0.25, abs=1e-12)
    assert at(result, "ramp", 0.5)[0] == pytest.approx(0.5, abs=1e-9)
    assert at(result, "ramp", 0.255)[0] == pytest.approx(0.255, abs=1e-9)


# ---------------------------------------------------------------- the event fixtures as Co-Simulation blocks
@pytest.mark.parametrize("version", VERSIONS)
def test_bouncing_ball_cs_block_matches_the_closed_form(model_fmus, version):
    """The FMU handles its impacts inside its steps; at every hit the block shows them exactly."""
    b = DiagramBuilder("ball")
    p = b.add(fmu_block("ball", model_fmus[f"bouncing_ball_fmi{version}"], "cs", communication_period_s=0.01))
    b.export_output(p.output("h"), "h")
    result = simulate(b.build(), 3.0)
    for t in np.arange(0.0, 3.0, 0.01):
        assert at(result, "h", t)[0] == pytest.approx(ball_height(t), abs=1e-12)


@pytest.mark.parametrize("version", VERSIONS)
def test_stair_cs_block_counts_its_steps_as_integer_and_real_outputs(model_fmus, version):
    b = DiagramBuilder("stair")
    p = b.add(fmu_block("stair", model_fmus[f"stair_fmi{version}"], "cs", communication_period_s=0.05))
    for port in ("y", "n", "x"):
        b.export_output(p.output(port), port)
    result = simulate(b.build(), 1.0)
    for k in range(21):
        t = 0.05 * k
        n = np.floor(t / 0.25 + 1e-9)
        assert at(result, "n", t)[0] == n and at(result, "y", t)[0] == n
        assert at(result, "x", t)[0] == pytest.approx(0.25 * n * (n - 1) / 2 + n * (t - 0.25 * n), abs=1e-12)
