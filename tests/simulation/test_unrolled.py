"""whole_run=True: the whole run as one compiled function (RK4), against CVODES."""

import numpy as np
import pytest

from blockrc import SimulationOptions, Simulator, simulate, simulate_batch
from blockrc.errors import ParameterError, SimulationError

from test_paths import sampled_pendulum

RK4 = dict(whole_run=True, step_s=2e-3)


def test_unrolled_run_equals_cvodes_to_the_step_error_with_the_same_record():
    d = sampled_pendulum()
    ref = simulate(d, 3.0, rtol=1e-12, atol=1e-12)
    r = simulate(d, 3.0, **RK4)
    assert np.array_equal(r.time, ref.time)
    assert r.events == ref.events
    for name in ("pend.theta", "sampler.y", "delay.y"):
        assert np.max(np.abs(r[name] - ref[name])) < 1e-8
    t = np.linspace(0.0, 3.0, 301)  # dense output between the recorded points
    assert np.max(np.abs(r.sample("pend.theta", t) - ref.sample("pend.theta", t))) < 1e-8
    fine = np.max(np.abs(r["pend.theta"] - ref["pend.theta"]))
    coarse = simulate(d, 3.0, whole_run=True, step_s=1.0)  # one step between recorded nodes
    assert np.max(np.abs(coarse["pend.theta"] - ref["pend.theta"])) > 10 * fine  # the step sets the accuracy


def test_unrolled_generated_c_equals_the_virtual_machine(tmp_path, monkeypatch):
    monkeypatch.setenv("BLOCKRC_CACHE_DIR", str(tmp_path))
    d = sampled_pendulum()
    vm = simulate(d, 1.0, **RK4)
    c = simulate(d, 1.0, jit=True, **RK4)
    assert np.max(np.abs(c["pend.theta"] - vm["pend.theta"])) < 1e-12


def test_unrolled_batch_is_one_mapped_call_and_equals_single_runs():
    d = sampled_pendulum()
    contexts = []
    for g in (9.81, 4.0):
        ctx = d.create_context()
        ctx.set_parameter("loop/pend", "g_over_l", g)
        contexts.append(ctx)
    batch = simulate_batch(d, 2.0, contexts, SimulationOptions(**RK4))
    for ctx, got in zip(contexts, batch):
        alone = simulate(d, 2.0, context=ctx, **RK4)
        assert np.max(np.abs(got["pend.theta"] - alone["pend.theta"])) <= 1e-12
    assert np.max(np.abs(batch[0]["pend.theta"] - batch[1]["pend.theta"])) > 1e-3


def test_unrolled_run_errors():
    with pytest.raises(ParameterError, match="needs a positive step"):
        SimulationOptions(whole_run=True)
    sim = Simulator(sampled_pendulum(), options=SimulationOptions(**RK4))
    sim.advance_to(0.5)
    with pytest.raises(SimulationError, match="call advance_to once"):
        sim.advance_to(1.0)
    with pytest.raises(SimulationError, match="needs every (continuous )?block to be symbolic"):
        simulate(sampled_pendulum(symbolic=False), 0.5, engine="compiled", **RK4)
