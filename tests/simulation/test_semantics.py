"""Each sentence of docs/semantics.md, pinned by a test (numbered as there)."""

import numpy as np
import pytest

from blockrc import Constant, DiagramBuilder, Gain, Integrator, SimulationOptions, Simulator, ZeroOrderHold, simulate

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


def _parabola_sampled(feedback: bool):
    """x = t^2 / 2 from two integrators, sampled by a 1 ms ZOH (fed back into the first if ``feedback``)."""
    b = DiagramBuilder("s10")
    c = b.add(Constant("one", 1.0))
    i1 = b.add(Integrator("i1"))
    i2 = b.add(Integrator("i2"))
    z = b.add(ZeroOrderHold("zoh", 0.001))
    b.connect(i1.output("y"), i2.input("u"))
    b.connect(i2.output("y"), z.input("u"))
    if feedback:
        from blockrc import Sum

        s = b.add(Sum("s", "+-"))
        b.connect(c.output("y"), s.input("u0"))
        b.connect(z.output("y"), s.input("u1"))
        b.connect(s.output("y"), i1.input("u"))
    else:
        b.connect(c.output("y"), i1.input("u"))
    b.export_output(z.output("y"), "ys")
    return b.build()


def test_s10_hits_the_continuous_part_does_not_read_fall_inside_intervals():
    d = _parabola_sampled(feedback=False)
    tight = SimulationOptions(rtol=1e-12, atol=1e-14)
    sim = Simulator(d, options=tight)
    rate = d.flat.leaves[[leaf.path for leaf in d.flat.leaves].index("s10/zoh")].rate
    assert sim.unread_rates == frozenset({rate})
    result = sim.advance_to(2.0)
    hits = np.arange(2001) * 1e-3
    held = result.sample("ys", hits)[:, 0]
    assert np.max(np.abs(held - hits**2 / 2)) < 1e-10  # each hit saw the state (to the solver tolerance)
    one_per_hit = simulate(d, 2.0, options=tight, record_nodes="all")  # one integration interval per hit
    per_hit = one_per_hit.sample("ys", hits)[:, 0]
    assert np.max(np.abs(per_hit - held)) < 1e-8  # the same to the solver tolerance, and no less accurate:
    assert np.max(np.abs(held - hits**2 / 2)) <= np.max(np.abs(per_hit - hits**2 / 2))
    assert len(result.time) < len(one_per_hit.time) / 4
    # a rate the continuous part reads ends every interval
    assert Simulator(_parabola_sampled(feedback=True)).unread_rates == frozenset()


# ---------------------------------------------------------------- state and time events (E1-E9)
import casadi as ca  # noqa: E402

from blockrc import LeafBlock, Step  # noqa: E402
from blockrc.errors import EventIterationError, ZenoError  # noqa: E402


class Fall(LeafBlock):
    """h' = -1 from h0; a witness on h with a configurable action."""

    def __init__(self, name, h0=1.0, direction="falling", reset=None, update=None, xd0=None):
        super().__init__(name)
        if xd0 is not None:
            self.declare_discrete_state(xd0)
        self.declare_continuous_state([h0], lambda t, x, u, p: ca.DM([-1.0]))
        self.declare_output("h", lambda t, x, u, p: x.continuous, depends_on=())
        self.declare_output("m", lambda t, x, u, p: x.discrete if xd0 is not None else ca.DM([0.0]), depends_on=())
        self.declare_witness("floor", lambda t, x, u, p: x.continuous[0], direction, reset=reset, update=update)


def _alone(block, *more):
    b = DiagramBuilder("s")
    b.add(block)
    for m in more:
        b.add(m)
    return b.build()


def test_e1_crossing_is_located_to_the_tolerance_and_ends_the_interval():
    r = simulate(_alone(Fall("f", 0.7)), 1.0, rtol=1e-12, atol=1e-14)
    (t_star,) = [e for e in r.events if e.kind == "state"]
    assert abs(t_star - 0.7) < 1e-11 and t_star >= 0.7 - 1e-12
    assert np.count_nonzero(r.time == t_star) == 2  # an interval ends at t* and the next starts there


def test_e2_state_event_then_time_event_then_sample_hit_at_one_instant():
    # a crossing at exactly 0.5 (guard t - 0.5) resets h to 2; a step at 0.5; ZOHs at 0.5 sample after the jumps
    class AtHalf(LeafBlock):
        def __init__(self, name):
            super().__init__(name)
            self.declare_continuous_state([1.0], lambda t, x, u, p: ca.DM([-1.0]))
            self.declare_output("h", lambda t, x, u, p: x.continuous, depends_on=())
            self.declare_witness("half", lambda t, x, u, p: t - 0.5, "rising", reset=lambda t, x, u, p: ca.DM([2.0]))

    f = AtHalf("f")
    st = Step("st", 0.5)
    zh = ZeroOrderHold("zh", 0.25)
    zs = ZeroOrderHold("zs", 0.25)
    b = DiagramBuilder("s")
    for blk in (f, st, zh, zs):
        b.add(blk)
    b.connect("f.h", "zh.u")
    b.connect("st.y", "zs.u")
    r = simulate(b.build(), 0.6, rtol=1e-12, atol=1e-14)
    kinds = [e.kind for e in r.events if abs(e - 0.5) < 1e-9]
    assert kinds == ["state", "time", "sample"]
    assert abs(r.sample("zh.y", 0.55)[0, 0] - 2.0) < 1e-9  # the hit saw the reset
    assert r.sample("zs.y", 0.55)[0, 0] == 1.0  # and the step


def test_e3_actions_see_the_values_just_before_and_chain_within_a_block():
    class Two(LeafBlock):
        def __init__(self, name):
            super().__init__(name)
            self.declare_discrete_state([0.0, 0.0])
            self.declare_continuous_state([1.0], lambda t, x, u, p: ca.DM([-1.0]))
            self.declare_output("m", lambda t, x, u, p: x.discrete, width=2, depends_on=())
            # both fire at h = 0; the first records h-, the second sees the first's update
            self.declare_witness("a", lambda t, x, u, p: x.continuous[0], "falling",
                                 update=lambda t, x, u, p: ca.vertcat(x.continuous[0] + 10, x.discrete[1]))
            self.declare_witness("b", lambda t, x, u, p: x.continuous[0], "falling",
                                 update=lambda t, x, u, p: ca.vertcat(x.discrete[0], x.discrete[0] + 1))

    r = simulate(_alone(Two("two")), 1.5, rtol=1e-12, atol=1e-14)
    m = r["two.m"][-1]
    assert abs(m[0] - 10.0) < 1e-9  # h- ~ 0
    assert abs(m[1] - 11.0) < 1e-9  # chained after "a"


def test_e4_a_jump_that_crosses_another_witness_fires_at_the_same_instant():
    # a: h falls through 0 -> its mode jumps to 5; b watches (mode - 3) rising: fires at the same t
    class Chain(LeafBlock):
        def __init__(self, name):
            super().__init__(name)
            self.declare_discrete_state([0.0, 0.0])
            self.declare_continuous_state([0.4], lambda t, x, u, p: ca.DM([-1.0]))
            self.declare_output("m", lambda t, x, u, p: x.discrete, width=2, depends_on=())
            self.declare_witness("a", lambda t, x, u, p: x.continuous[0], "falling",
                                 update=lambda t, x, u, p: ca.vertcat(5, x.discrete[1]))
            self.declare_witness("b", lambda t, x, u, p: x.discrete[0] - 3, "rising",
                                 update=lambda t, x, u, p: ca.vertcat(x.discrete[0], 1))

    r = simulate(_alone(Chain("c")), 1.0, rtol=1e-12, atol=1e-14)
    ev = [(e.name, float(e)) for e in r.events if e.kind == "state"]
    assert [n for n, _ in ev] == ["a", "b"] and ev[0][1] == ev[1][1]
    assert r["c.m"][-1].tolist() == [5.0, 1.0]


def test_e5_events_that_never_settle_raise_a_named_error():
    # the update flips a mode that the guard reads: it crosses again at once, forever
    b = DiagramBuilder("s")

    class Flip(LeafBlock):
        def __init__(self, name):
            super().__init__(name)
            self.declare_discrete_state([1.0])
            self.declare_continuous_state([0.3], lambda t, x, u, p: ca.DM([-1.0]))
            self.declare_output("h", lambda t, x, u, p: x.continuous, depends_on=())
            self.declare_witness("w", lambda t, x, u, p: x.discrete[0] * (x.continuous[0] - 0.1), "both",
                                 update=lambda t, x, u, p: -x.discrete)

    b.add(Flip("flip"))
    with pytest.raises(EventIterationError, match=r"(?s)did not settle.*time: 0\.2.*s/flip:w"):
        simulate(b.build(), 1.0, rtol=1e-12, atol=1e-14)


def test_e6_accumulating_events_raise_zeno_error_at_the_time():
    # h' = -1 and each crossing of 0 resets h to half the time left to t = 1: events accumulate at 1
    f = Fall("f", 0.5, reset=lambda t, x, u, p: 0.5 * (1 - t) + 0 * x.continuous)
    with pytest.raises(ZenoError, match=r"(?s)accumulate.*8 consecutive events less than 1e-09 s.*s/f:floor") as info:
        simulate(_alone(f), 2.0, rtol=1e-12, atol=1e-14, zeno_events=8)
    assert abs(info.value.partial_result.time[-1] - 1.0) < 1e-6


def test_e7_a_witness_reset_to_zero_takes_the_side_its_rate_points_to():
    # h falls to 0, is reset to 0 with h' = +1 afterwards (mode): the next falling crossing is found
    class Bounce(LeafBlock):
        def __init__(self, name):
            super().__init__(name)
            self.declare_discrete_state([-1.0])
            self.declare_continuous_state([0.2], lambda t, x, u, p: x.discrete)
            self.declare_output("h", lambda t, x, u, p: x.continuous, depends_on=())
            self.declare_witness("floor", lambda t, x, u, p: x.continuous[0], "falling",
                                 reset=lambda t, x, u, p: ca.DM([0.0]), update=lambda t, x, u, p: ca.DM([1.0]))
            self.declare_witness("roof", lambda t, x, u, p: x.continuous[0] - 0.001, "rising",
                                 update=lambda t, x, u, p: ca.DM([-1.0]))

    r = simulate(_alone(Bounce("b")), 0.21, rtol=1e-12, atol=1e-14)
    floors = [float(e) for e in r.events if e.name == "floor"]
    assert floors[0] == pytest.approx(0.2, abs=1e-11) and floors[1] == pytest.approx(0.202, abs=1e-11)


def test_e8_events_are_recorded_with_both_limits_and_named():
    r = simulate(_alone(Fall("f", 0.5, reset=lambda t, x, u, p: ca.DM([3.0]))), 1.0, rtol=1e-12, atol=1e-14)
    (e,) = [e for e in r.events if e.kind == "state"]
    assert (e.block, e.name) == ("s/f", "floor") and e == float(e)
    k = np.flatnonzero(r.time == e)
    assert r["f.h"][k[0], 0] <= 0 and r["f.h"][k[1], 0] == 3.0
    assert r.sample("f.h", float(e))[0, 0] == 3.0  # right-continuous


def test_e9_time_events_land_exactly_and_coincide_with_decimal_hits():
    b = DiagramBuilder("s")
    st = b.add(Step("st", 0.3))
    zoh = b.add(ZeroOrderHold("z", 0.1))
    b.connect(st.output("y"), zoh.input("u"))
    r = simulate(b.build(), 0.5)
    at = [e.kind for e in r.events if e == 0.3]
    assert at == ["time", "sample"]
    assert r.sample("z.y", 0.3)[0, 0] == 1.0


def test_run_state_snapshot_continues_exactly():
    d = _alone(Fall("f", 0.5, reset=lambda t, x, u, p: ca.DM([0.3])))
    whole = simulate(d, 1.5, rtol=1e-12, atol=1e-14)
    with Simulator(d, options=SimulationOptions(rtol=1e-12, atol=1e-14)) as sim:
        sim.advance_to(0.6)
        snap = sim.context
    assert snap.time == 0.6
    rest = simulate(d, 1.5, context=snap, rtol=1e-12, atol=1e-14)
    assert [float(e) for e in rest.events if e.kind == "state"] == pytest.approx(
        [float(e) for e in whole.events if e.kind == "state" and e > 0.6], abs=1e-12)
    assert rest["f.h"][-1, 0] == pytest.approx(whole["f.h"][-1, 0], abs=1e-12)
