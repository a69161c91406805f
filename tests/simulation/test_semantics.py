"""Each sentence of docs/semantics.md, pinned by a test (numbered as there)."""

import numpy as np
import pytest

from blockrc import Constant, DiagramBuilder, Gain, Integrator, Simulator, ZeroOrderHold, simulate

from conftest import Clock, Counter, UnitDelayT


def test_s1_multirate_hits_exactly_over_1000_s():
    b = DiagramBuilder("m")
    b.add(Counter("fast", 0.1))
    b.add(Counter("slow", 0.25, 0.05))
    d = b.build()
    r = simulate(d, 1000.0)
    ev = np.array(r.events)
    expected = sorted({k / 10 for k in range(10001)} | {(5 + 25 * k) / 100 for k in range(4000)})
    assert ev.tolist() == expected  # exact floats, no drift
    assert r["fast.y"][-1, 0] == 10000  # the count before the last hit at 1000 s
    assert r["slow.y"][-1, 0] == 3999


def test_s2_hit_sees_inputs_at_t_k_and_updates_are_simultaneous():
    # clock -> ZOH (feedthrough at the hit) -> unit delay, both at 0.1 s
    b = DiagramBuilder("s")
    c = b.add(Clock("clock"))
    z = b.add(ZeroOrderHold("zoh", 0.1))
    dl = b.add(UnitDelayT("delay", 0.1))
    b.connect(c.output("y"), z.input("u"))
    b.connect(z.output("y"), dl.input("u"))
    r = simulate(b.build(), 1.0)
    t = np.array([0.35, 0.55, 0.95])
    assert np.allclose(r.sample("zoh.y", t).ravel(), [0.3, 0.5, 0.9], atol=1e-15)
    assert np.allclose(r.sample("delay.y", t).ravel(), [0.2, 0.4, 0.8], atol=1e-15)


def test_s3_outputs_are_held_between_hits():
    b = DiagramBuilder("s")
    c = b.add(Clock("clock"))
    z = b.add(ZeroOrderHold("zoh", 0.25))
    b.connect(c.output("y"), z.input("u"))
    r = simulate(b.build(), 1.0)
    t = r.time
    y = r["zoh.y"].ravel()
    inside = (t > 0.25) & (t < 0.5)
    assert inside.sum() > 5 and np.all(y[inside] == 0.25)


def test_s4_output_before_first_hit_uses_zero_inputs_and_initial_state():
    b = DiagramBuilder("s")
    c = b.add(Constant("c", 7.0))
    z = b.add(ZeroOrderHold("zoh", 1.0, 0.5))
    dl = b.add(UnitDelayT("delay", 1.0, x0=3.0))
    b.connect(c.output("y"), z.input("u"))
    b.connect(c.output("y"), dl.input("u"))
    r = simulate(b.build(), 1.0)
    assert r.sample("zoh.y", 0.25)[0, 0] == 0.0
    assert r.sample("zoh.y", 0.75)[0, 0] == 7.0
    assert r.sample("delay.y", 0.25)[0, 0] == 3.0


def _order_diagram(order):
    b = DiagramBuilder("s")
    blocks = {
        "clock": Clock("clock"),
        "zoh": ZeroOrderHold("zoh", 0.1),
        "gain": Gain("gain", 2.0),
        "delay": UnitDelayT("delay", 0.1),
    }
    for name in order:
        b.add(blocks[name])
    b.connect("clock.y", "zoh.u")
    b.connect("zoh.y", "gain.u")
    b.connect("gain.y", "delay.u")
    return b.build()


def test_s5_simultaneous_events_follow_data_flow_not_insertion_order():
    r1 = simulate(_order_diagram(["clock", "zoh", "gain", "delay"]), 1.0)
    r2 = simulate(_order_diagram(["delay", "gain", "zoh", "clock"]), 1.0)
    assert np.array_equal(r1["s/delay.y"], r2["s/delay.y"])
    assert r1.sample("delay.y", 0.55)[0, 0] == pytest.approx(0.8, abs=1e-15)


def test_s6_continuous_blocks_see_discrete_outputs_as_exact_staircases():
    b = DiagramBuilder("s")
    c = b.add(Clock("clock"))
    z = b.add(ZeroOrderHold("zoh", 0.1))
    i = b.add(Integrator("int"))
    b.connect(c.output("y"), z.input("u"))
    b.connect(z.output("y"), i.input("u"))
    r = simulate(b.build(), 1.0, rtol=1e-12, atol=1e-14)
    # integral of the staircase k*0.1 on [0.1k, 0.1(k+1)): sum_k 0.1 * 0.1 k = 0.45 at t = 1
    assert r["int.y"][-1, 0] == pytest.approx(0.45, abs=1e-13)
    assert r.sample("int.y", 0.55)[0, 0] == pytest.approx(0.1 + 0.05 * 0.5, abs=1e-13)


def test_s7_events_at_the_stop_time_are_processed():
    b = DiagramBuilder("s")
    b.add(Counter("n", 0.5))
    r = simulate(b.build(), 2.0)
    assert r.events[-1] == 2.0
    assert r.sample("n.y", 2.0)[0, 0] == 4


def test_s8_an_event_instant_is_recorded_with_both_limits():
    b = DiagramBuilder("s")
    c = b.add(Clock("clock"))
    z = b.add(ZeroOrderHold("zoh", 0.5))
    b.connect(c.output("y"), z.input("u"))
    r = simulate(b.build(), 1.0)
    at = np.flatnonzero(r.time == 0.5)
    assert len(at) == 2
    assert r["zoh.y"][at, 0].tolist() == [0.0, 0.5]
    assert r.sample("zoh.y", 0.5)[0, 0] == 0.5  # dense output is right-continuous


def test_s9_advance_in_pieces_reaches_the_same_state():
    b = DiagramBuilder("s")
    c = b.add(Clock("clock"))
    z = b.add(ZeroOrderHold("zoh", 0.1))
    i = b.add(Integrator("int"))
    b.connect(c.output("y"), z.input("u"))
    b.connect(z.output("y"), i.input("u"))
    d = b.build()
    sim = Simulator(d)
    for t in (0.3, 0.65, 1.0):
        sim.advance_to(t)
    whole = simulate(d, 1.0)
    assert sim.result["int.y"][-1, 0] == pytest.approx(whole["int.y"][-1, 0], abs=1e-12)
    assert sim.result.events == whole.events
