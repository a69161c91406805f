"""What a run derives from a diagram (layout, numeric and compiled functions) lives with the diagram."""

import copy
import gc
import weakref

import numpy as np

from blockrc import Constant, DiagramBuilder, Integrator, Simulator, ZeroOrderHold, simulate


def ramp():
    b = DiagramBuilder("ramp")
    c, x, s = b.add(Constant("c", 2.0)), b.add(Integrator("x")), b.add(ZeroOrderHold("s", 0.1))
    b.connect(c.output("y"), x.input("u"))
    b.connect(x.output("y"), s.input("u"))
    b.export_output(s.output("y"), "y")
    return b.build()


def test_a_simulated_diagram_is_freed_when_it_is_no_longer_used():
    d = ramp()
    for engine in ("compiled", "interpreted"):
        simulate(d, 1.0, engine=engine)
    gone = weakref.ref(d)
    del d
    gc.collect()
    assert gone() is None


def test_a_derived_value_is_made_once():
    d = ramp()
    calls = []
    first = d.derived("answer", lambda: calls.append(1) or [42])
    assert d.derived("answer", lambda: calls.append(1) or [0]) is first and calls == [1]


def test_runs_of_one_diagram_share_its_functions():
    d = ramp()
    one, two = Simulator(d), Simulator(d)
    assert one.engine is two.engine and one.layout is two.layout and one.numeric is two.numeric


def test_a_copied_diagram_derives_its_own():
    d = ramp()
    first = simulate(d, 1.0)
    other = copy.deepcopy(d)
    assert Simulator(other).engine is not Simulator(d).engine
    r = simulate(other, 1.0)
    np.testing.assert_array_equal(r.sample("y", [0.25, 0.95]), first.sample("y", [0.25, 0.95]))
