"""Compiled and interpreted paths: same numbers; the compiled one runs no Python per step."""

import numpy as np
import pytest

from blockrc import Constant, DiagramBuilder, Gain, Integrator, SimulationOptions, Simulator, ZeroOrderHold, simulate
from blockrc.errors import SimulationError

from conftest import Clock, Pendulum, UnitDelayT

TIGHT = dict(rtol=1e-12, atol=1e-12)


def sampled_pendulum(symbolic=True):
    """A sampled-data loop: pendulum, ZOH sampler, discrete P controller with a delay."""
    b = DiagramBuilder("loop")
    pend = b.add(Pendulum("pend", symbolic=symbolic))
    zoh = b.add(ZeroOrderHold("sampler", 0.05))
    k = b.add(Gain("k", -2.0))
    dl = b.add(UnitDelayT("delay", 0.05))
    b.connect(pend.output("theta"), zoh.input("u"))
    b.connect(zoh.output("y"), k.input("u"))
    b.connect(k.output("y"), dl.input("u"))
    b.connect(dl.output("y"), pend.input("u"))
    return b.build()


def test_paths_agree_on_a_sampled_nonlinear_loop():
    d = sampled_pendulum()
    rc = simulate(d, 3.0, engine="compiled", **TIGHT)
    ri = simulate(d, 3.0, engine="interpreted", **TIGHT)
    assert rc.engine == "compiled" and ri.engine == "interpreted"
    assert np.array_equal(rc.time, ri.time)
    for name in ("pend.theta", "sampler.y", "delay.y"):
        assert np.max(np.abs(rc[name] - ri[name])) < 1e-9


def test_paths_agree_on_a_linear_chain():
    b = DiagramBuilder("chain")
    c = b.add(Constant("c", [1.0, -0.5]))
    i1 = b.add(Integrator("i1", [0.0, 0.0]))
    g = b.add(Gain("g", [[-1.0, 0.5], [0.0, -2.0]]))
    i2 = b.add(Integrator("i2", [1.0, 0.0]))
    b.connect(c.output("y"), i1.input("u"))
    b.connect(i2.output("y"), g.input("u"))
    b.connect(g.output("y"), i2.input("u"))
    d = b.build()
    rc = simulate(d, 2.0, engine="compiled", **TIGHT)
    ri = simulate(d, 2.0, engine="interpreted", **TIGHT)
    assert np.max(np.abs(rc["i2.y"] - ri["i2.y"])) < 1e-9
    assert np.max(np.abs(rc["i1.y"][-1] - [2.0, -1.0])) < 1e-12


def test_auto_path_picks_interpreted_for_python_blocks():
    d = sampled_pendulum(symbolic=False)
    r = simulate(d, 0.5)
    assert r.engine == "interpreted"
    with pytest.raises(SimulationError, match=r"(?s)compiled path needs every continuous block to be symbolic.*loop/pend"):
        simulate(d, 0.5, engine="compiled")


def test_compiled_path_calls_no_python_per_integrator_step():
    d = sampled_pendulum()
    opts = SimulationOptions(engine="compiled", rtol=1e-10, atol=1e-12)
    sim = Simulator(d, options=opts)
    sim.advance_to(0.0)  # builds the fused function: the callbacks are traced here
    traced = Pendulum.calls
    sim.advance_to(5.0)
    steps = sim.engine.integrator_stats()["nsteps"]
    assert steps > 5  # CVODES took many steps in the last interval alone
    assert Pendulum.calls == traced  # and the Python callback was never called
    # a Python (non-symbolic) block on the interpreted path, by contrast, runs at every RHS evaluation
    sim_i = Simulator(sampled_pendulum(symbolic=False), options=opts.with_(engine="interpreted"))
    before = Pendulum.calls
    sim_i.advance_to(0.2)
    assert Pendulum.calls - before > 50


def test_two_contexts_interleaved_equal_runs_alone():
    d = sampled_pendulum()
    c1 = d.create_context()
    c2 = d.create_context()
    c2.set_continuous_state("pend", [0.3, 1.0])
    c2.set_parameter("pend", "c", 0.1)
    alone1 = simulate(d, 2.0, context=c1)
    alone2 = simulate(d, 2.0, context=c2)
    s1, s2 = Simulator(d, c1), Simulator(d, c2)
    for t in np.arange(0.1, 2.01, 0.1):
        s1.advance_to(round(t, 10))
        s2.advance_to(round(t, 10))
    for alone, inter in ((alone1, s1.result), (alone2, s2.result)):
        a = alone.sample("pend.theta", np.linspace(0, 2, 41))
        b = inter.sample("pend.theta", np.linspace(0, 2, 41))
        assert np.max(np.abs(a - b)) < 1e-8
    assert np.max(np.abs(alone1["pend.theta"][-1] - alone2["pend.theta"][-1])) > 1e-3
    # the caller's context is never modified
    assert c2.get_continuous_state("pend").tolist() == [0.3, 1.0]


def test_jit_compiled_c_gives_the_same_numbers():
    d = sampled_pendulum()
    r0 = simulate(d, 1.0, engine="compiled", **TIGHT)
    r1 = simulate(d, 1.0, engine="compiled", jit=True, **TIGHT)
    assert np.max(np.abs(r0["pend.theta"] - r1["pend.theta"])) < 1e-12
