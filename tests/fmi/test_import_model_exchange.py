"""Model Exchange FMUs as continuous blocks: against the analytic lag and native blocks."""

from __future__ import annotations

import gc

import numpy as np
import pytest

from blockrc import Constant, DiagramBuilder, Gain, Simulator, Sine, StateSpace, Sum, simulate
from blockrc.fmi.importing import ModelExchangeFmu, fmu_block, live_instances



VERSIONS = ["lag_fmi2", "lag_fmi3"]
TIGHT = {"rtol": 1e-10, "atol": 1e-12}


def native_lag(name="plant", T=(0.5, 2.0), k=1.0, x0=(0.0, 0.0)):
    """The fixture's plant as a native block: x' = (k u - x) / T, y = x."""
    T = np.asarray(T, float)
    return StateSpace(name, np.diag(-1 / T), np.diag(k / T), np.eye(2), x0=np.asarray(x0, float))


def open_loop(plant, u=(1.0, -0.5)):
    b = DiagramBuilder("open_loop")
    src = b.add(Constant("u", list(u)))
    p = b.add(plant)
    b.connect(src.output("y"), p.input("u"))
    b.export_output(p.output("y"), "y")
    return b.build()


def closed_loop(plant):
    """y tracks a sine through a proportional controller: u = 2 (r - y)."""
    b = DiagramBuilder("closed_loop")
    r = b.add(Sine("r", amplitude=[1.0, 0.5], frequency_hz=0.5))
    e = b.add(Sum("e", "+-"))
    kp = b.add(Gain("kp", 2.0))
    p = b.add(plant)
    b.connect(r.output("y"), e.input(e.input_names[0]))
    b.connect(p.output("y"), e.input(e.input_names[1]))
    b.connect(e.output("y"), kp.input("u"))
    b.connect(kp.output("y"), p.input("u"))
    b.export_output(p.output("y"), "y")
    return b.build()


def lag_solution(t, u, T, k, x0):
    T, u, x0 = (np.asarray(v, float) for v in (T, u, x0))
    return k * u + (x0 - k * u) * np.exp(-t / T)


def at(result, name, t):
    """A signal's value at ``t`` (dense output), as a vector."""
    return np.asarray(result.sample(name, t)).reshape(-1)


def max_difference(res_a, res_b, name, times):
    return max(float(np.max(np.abs(at(res_a, name, t) - at(res_b, name, t)))) for t in times)


@pytest.mark.parametrize("name", VERSIONS)
def test_parameters_and_start_values_are_applied(fmus, name):
    block = fmu_block("plant", fmus[name], "me", parameters={"k": 2.0, "T": [0.25, 1.0]}, start_values={"x": [0.3, -0.2]})
    assert isinstance(block, ModelExchangeFmu)
    np.testing.assert_array_equal(block.initial_continuous_state, [0.3, -0.2])
    result = simulate(open_loop(block), 2.0, **TIGHT)
    assert result.engine == "interpreted"
    for t in (0.1, 0.5, 1.3, 2.0):
        np.testing.assert_allclose(at(result, "y", t), lag_solution(t, (1.0, -0.5), (0.25, 1.0), 2.0, (0.3, -0.2)), atol=1e-8)


@pytest.mark.parametrize("name", VERSIONS)
def test_context_parameter_reaches_the_fmu(fmus, name):
    diagram = open_loop(fmu_block("plant", fmus[name], "me"))
    ctx = diagram.create_context()
    ctx.set_parameter("plant", "k", 3.0)
    ctx.set_parameter("plant", "T", [1.0, 0.5])
    result = simulate(diagram, 1.0, context=ctx, **TIGHT)
    np.testing.assert_allclose(at(result, "y", 1.0), lag_solution(1.0, (1.0, -0.5), (1.0, 0.5), 3.0, (0, 0)), atol=1e-8)


@pytest.mark.parametrize("name", VERSIONS)
def test_closed_loop_matches_native_blocks(fmus, name):
    native = simulate(closed_loop(native_lag()), 2.0, **TIGHT)
    imported = simulate(closed_loop(fmu_block("plant", fmus[name], "me")), 2.0, **TIGHT)
    diff = max_difference(native, imported, "y", np.linspace(0.0, 2.0, 81))
    assert diff < 1e-8, diff
    assert np.max(np.abs(at(native, "y", 2.0))) > 0.1  # the loop did something


def test_instances_are_per_run_and_freed(fmus):
    block = fmu_block("plant", fmus["lag_fmi3"], "me")
    diagram = closed_loop(block)
    ctx_a, ctx_b = diagram.create_context(), diagram.create_context()
    ctx_b.set_parameter("plant", "k", 0.5)
    alone_a = simulate(diagram, 1.0, context=ctx_a, **TIGHT)
    alone_b = simulate(diagram, 1.0, context=ctx_b, **TIGHT)
    gc.collect()
    assert block.open_instances == 0 and live_instances() == 0
    sim_a = Simulator(diagram, ctx_a, alone_a_options())
    sim_b = Simulator(diagram, ctx_b, alone_a_options())
    for t in (0.25, 0.5, 0.75, 1.0):  # interleaved runs of one diagram
        sim_a.advance_to(t)
        sim_b.advance_to(t)
    assert block.open_instances == 2  # one per run
    np.testing.assert_allclose(at(sim_a.result, "y", 1.0), at(alone_a, "y", 1.0), atol=1e-9)
    np.testing.assert_allclose(at(sim_b.result, "y", 1.0), at(alone_b, "y", 1.0), atol=1e-9)
    assert np.max(np.abs(at(alone_a, "y", 1.0) - at(alone_b, "y", 1.0))) > 0.05
    del sim_a, sim_b
    gc.collect()
    assert block.open_instances == 0 and live_instances() == 0


def alone_a_options():
    from blockrc import SimulationOptions

    return SimulationOptions(**TIGHT)


def test_ignore_event_indicators_runs(fmus):
    block = fmu_block("plant", fmus["lag_fmi2_events"], "me", ignore_event_indicators=True)
    result = simulate(open_loop(block), 1.0, **TIGHT)
    np.testing.assert_allclose(at(result, "y", 1.0), lag_solution(1.0, (1.0, -0.5), (0.5, 2.0), 1.0, (0, 0)), atol=1e-8)


def test_direct_feedthrough_follows_the_model_structure(fmus):
    from blockrc.errors import AlgebraicLoopError

    block = fmu_block("plant", fmus["lag_fmi2_feedthrough"], "me")
    assert block.output_names == ("y", "w")
    assert block.outputs[0].depends_on == () and block.outputs[1].depends_on == (0,)  # w = u_1 + x_1
    b = DiagramBuilder("feedthrough")
    src = b.add(Constant("u", [1.0, -0.5]))
    p = b.add(block)
    b.connect(src.output("y"), p.input("u"))
    b.export_output(p.output("w"), "w")
    result = simulate(b.build(), 1.0, **TIGHT)
    x1 = lag_solution(1.0, (1.0, -0.5), (0.5, 2.0), 1.0, (0, 0))[0]
    np.testing.assert_allclose(at(result, "w", 1.0), [1.0 + x1], atol=1e-8)
    # w fed back to u through a gain is an algebraic loop, found at build time
    b = DiagramBuilder("loop")
    p = b.add(fmu_block("plant", fmus["lag_fmi2_feedthrough"], "me"))
    g = b.add(Gain("g", [[0.5], [0.5]]))
    b.connect(p.output("w"), g.input("u"))
    b.connect(g.output("y"), p.input("u"))
    with pytest.raises(AlgebraicLoopError):
        b.build()
