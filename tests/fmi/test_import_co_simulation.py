"""Co-Simulation FMUs as periodic blocks: semantics, accuracy, parameters, instances."""

from __future__ import annotations

import gc

import numpy as np
import pytest

from blockrc import Constant, DiagramBuilder, Gain, SimulationOptions, Simulator, Sine, StateSpace, Sum, ZeroOrderHold, simulate
from blockrc.fmi.importing import CoSimulationFmu, fmu_block, live_instances



VERSIONS = ["lag_fmi2", "lag_fmi3"]
TIGHT = {"rtol": 1e-10, "atol": 1e-12}


def native_lag(name="plant", T=(0.5, 2.0), k=1.0):
    T = np.asarray(T, float)
    return StateSpace(name, np.diag(-1 / T), np.diag(k / T), np.eye(2))


def loop(plant, sampled_period=None):
    """u = 2 (r - y), r a sine; with ``sampled_period`` the error goes through a ZOH."""
    b = DiagramBuilder("loop")
    r = b.add(Sine("r", amplitude=[1.0, 0.5], frequency_hz=0.5))
    e = b.add(Sum("e", "+-"))
    kp = b.add(Gain("kp", 2.0))
    p = b.add(plant)
    b.connect(r.output("y"), e.input(e.input_names[0]))
    b.connect(p.output("y"), e.input(e.input_names[1]))
    if sampled_period is None:
        b.connect(e.output("y"), kp.input("u"))
    else:
        z = b.add(ZeroOrderHold("zoh", sampled_period))
        b.connect(e.output("y"), z.input("u"))
        b.connect(z.output("y"), kp.input("u"))
    b.connect(kp.output("y"), p.input("u"))
    b.export_output(p.output("y"), "y")
    return b.build()


def at(result, name, t):
    return np.asarray(result.sample(name, t)).reshape(-1)


def max_difference_at_hits(res_a, res_b, h, stop):
    n = int(round(stop / h))
    return max(float(np.max(np.abs(at(res_a, "y", k * h) - at(res_b, "y", k * h)))) for k in range(0, n + 1, max(1, n // 100)))


@pytest.mark.parametrize("name", VERSIONS)
def test_sampled_loop_equals_native_plant(fmus, name):
    """With the controller sampled at the communication period, the CS FMU (exact
    lag over each step) sees exactly what the native plant sees: agreement is the
    native integrator's error."""
    h = 0.05
    native = simulate(loop(native_lag(), h), 2.0, **TIGHT)
    block = fmu_block("plant", fmus[name], "cs", communication_period_s=h)
    imported = simulate(loop(block, h), 2.0, **TIGHT)
    assert imported.engine == "compiled"  # periodic non-symbolic blocks keep the compiled path
    diff = max_difference_at_hits(native, imported, h, 2.0)
    assert diff < 1e-8, diff


@pytest.mark.parametrize("name", VERSIONS)
def test_continuous_loop_has_first_order_communication_error(fmus, name):
    """With a continuous controller the FMU sees u held over each step: the error
    is O(h) -- bounded and halving with h."""
    native = simulate(loop(native_lag()), 2.0, **TIGHT)
    errors = []
    for h in (0.04, 0.02):
        block = fmu_block("plant", fmus[name], "cs", communication_period_s=h)
        errors.append(max_difference_at_hits(native, simulate(loop(block), 2.0, **TIGHT), h, 2.0))
    # bound: |dy/dt| <= ~1.6 here, y lags u by one step: error <= 2 * h
    assert errors[0] < 2 * 0.04 and errors[1] < 2 * 0.02, errors
    assert 1.7 < errors[0] / errors[1] < 2.3, errors


@pytest.mark.parametrize("name", VERSIONS)
def test_hits_held_outputs_parameters_and_start_values(fmus, name):
    """Open loop, constant input: y at each hit is the exact lag solution (the
    fixture's step is exact); between hits y is held."""
    h = 0.1
    block = fmu_block(
        "plant", fmus[name], "cs", communication_period_s=h, parameters={"k": 2.0, "T": [0.25, 1.0]},
        start_values={"x": [0.3, -0.2]},
    )
    assert isinstance(block, CoSimulationFmu)
    b = DiagramBuilder("open")
    c = b.add(Constant("u", [1.0, -0.5]))
    p = b.add(block)
    b.connect(c.output("y"), p.input("u"))
    b.export_output(p.output("y"), "y")
    result = simulate(b.build(), 1.0)
    T, k, u, x0 = np.array([0.25, 1.0]), 2.0, np.array([1.0, -0.5]), np.array([0.3, -0.2])
    for n in range(11):
        t = n * h
        np.testing.assert_allclose(at(result, "y", t), k * u + (x0 - k * u) * np.exp(-t / T), atol=1e-12)
    np.testing.assert_array_equal(at(result, "y", 0.35), at(result, "y", 0.3))


def test_offset_and_default_step(fmus):
    block = fmu_block("plant", fmus["lag_fmi2"], "cs", communication_period_s=0.1, offset_s=0.05)
    b = DiagramBuilder("open")
    c = b.add(Constant("u", [1.0, 1.0]))
    p = b.add(block)
    b.connect(c.output("y"), p.input("u"))
    b.export_output(p.output("y"), "y")
    result = simulate(b.build(), 0.5)
    np.testing.assert_array_equal(at(result, "y", 0.04), [0.0, 0.0])  # before the first hit: initial outputs
    np.testing.assert_allclose(at(result, "y", 0.15), 1 - np.exp(-0.1 / np.array([0.5, 2.0])), atol=1e-12)  # FMU starts at 0.05


def test_contexts_have_their_own_instance(fmus):
    h = 0.05
    block = fmu_block("plant", fmus["lag_fmi3"], "cs", communication_period_s=h)
    diagram = loop(block, h)
    ctx_a, ctx_b = diagram.create_context(), diagram.create_context()
    ctx_b.set_parameter("plant", "T", [1.0, 1.0])
    alone_a = simulate(diagram, 1.0, context=ctx_a)
    alone_b = simulate(diagram, 1.0, context=ctx_b)
    gc.collect()
    assert live_instances() == 0
    sim_a, sim_b = Simulator(diagram, ctx_a, SimulationOptions()), Simulator(diagram, ctx_b, SimulationOptions())
    for t in (0.25, 0.5, 0.75, 1.0):
        sim_a.advance_to(t)
        sim_b.advance_to(t)
    assert block.open_instances == 2
    np.testing.assert_array_equal(at(sim_a.result, "y", 1.0), at(alone_a, "y", 1.0))
    np.testing.assert_array_equal(at(sim_b.result, "y", 1.0), at(alone_b, "y", 1.0))
    assert np.max(np.abs(at(alone_a, "y", 1.0) - at(alone_b, "y", 1.0))) > 0.05
    del sim_a, sim_b
    gc.collect()
    assert block.open_instances == 0 and live_instances() == 0


def test_once_per_process_fmu_refuses_a_second_open_instance(fmus, tmp_path):
    import zipfile

    from blockrc.errors import FmuError

    path = tmp_path / "once.fmu"
    with zipfile.ZipFile(fmus["lag_fmi2"]) as src, zipfile.ZipFile(path, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "modelDescription.xml":
                data = data.replace(b'<CoSimulation modelIdentifier="lag"', b'<CoSimulation modelIdentifier="lag" canBeInstantiatedOnlyOncePerProcess="true"')
            dst.writestr(item, data)
    block = fmu_block("plant", path, "cs", communication_period_s=0.05)
    diagram = loop(block, 0.05)
    sim_a = Simulator(diagram)
    sim_a.advance_to(0.1)
    with pytest.raises(FmuError, match="only once per process"):
        Simulator(diagram).advance_to(0.1)
    del sim_a
    gc.collect()
    simulate(diagram, 0.1)  # the first run's instance was freed with it
    gc.collect()
    assert live_instances() == 0
