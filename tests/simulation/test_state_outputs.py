"""Outputs read from the discrete state (``declare_output(..., state_slice=...)``).

A non-symbolic periodic block whose output is a slice of its discrete state is
read from the state in fused sample hits: the numbers are those of block-by-block
evaluation, and the output callback is not called there.
"""

import numpy as np
import pytest

from blockrc import Constant, DiagramBuilder, Gain, Integrator, LeafBlock, simulate
from blockrc.errors import BlockDefinitionError


class Filter(LeafBlock):
    """A first-order filter in Python: ``y_{k+1} = a y_k + u_k``; the state is ``[hits, y]``."""

    def __init__(self, name, period=0.01, a=0.5, state_slice=slice(1, 2), depends_on=()):
        super().__init__(name, symbolic=False)
        self.output_calls = 0
        self.declare_input("u", 1)
        self.declare_discrete_state([0.0, 0.0])
        self.declare_periodic_update(period, 0, lambda t, x, u, p: np.array([x.discrete[0] + 1, a * x.discrete[1] + u[0][0]]))
        self.declare_output("y", self._output, depends_on=depends_on, state_slice=state_slice)

    def _output(self, t, x, u, p):
        self.output_calls += 1
        return x.discrete[1:2]


def held_loop(block):
    """Constant -> filter -> gain, exported: nothing varies between hits."""
    b = DiagramBuilder("held")
    c, f, g = b.add(Constant("c", 1.0)), b.add(block), b.add(Gain("g", 2.0))
    b.connect(c.output("y"), f.input("u"))
    b.connect(f.output("y"), g.input("u"))
    b.export_output(g.output("y"), "y")
    return b.build()


def integrated_loop(block):
    """The filter's output integrated: the continuous part reads the filter."""
    b = DiagramBuilder("integrated")
    c, f, i = b.add(Constant("c", 1.0)), b.add(block), b.add(Integrator("i"))
    b.connect(c.output("y"), f.input("u"))
    b.connect(f.output("y"), i.input("u"))
    b.export_output(i.output("y"), "y")
    return b.build()


@pytest.mark.parametrize("loop", [held_loop, integrated_loop])
def test_an_output_read_from_the_state_gives_the_block_by_block_numbers(loop):
    fused, plain = Filter("f"), Filter("f")
    rc = simulate(loop(fused), 0.5, engine="compiled", rtol=1e-12, atol=1e-12)
    ri = simulate(loop(plain), 0.5, engine="interpreted", rtol=1e-12, atol=1e-12)
    t = np.linspace(0.0, 0.5, 101)
    assert np.max(np.abs(rc.sample("y", t) - ri.sample("y", t))) < 1e-12
    assert np.max(np.abs(rc.sample("f.y", t) - ri.sample("f.y", t))) == 0.0
    # the closed form at the hits: y_k = 2 (1 - 0.5^k)
    k = np.arange(1, 50)
    assert np.allclose(rc.sample("f.y", k * 0.01)[:, 0], 2 * (1 - 0.5 ** k), rtol=0, atol=1e-15)
    # 51 hits: block by block calls the output at each; fused hits read the state instead
    assert plain.output_calls >= 51
    assert fused.output_calls <= 3


def test_an_output_read_from_the_state_needs_no_feedthrough():
    with pytest.raises(BlockDefinitionError, match="cannot depend on the inputs") as info:
        Filter("f", depends_on=("u",))
    assert info.value.context["block"] == "f" and info.value.context["port"] == "y"


@pytest.mark.parametrize("bad", [slice(1, None), slice(0, 2, 2), slice(-1, 0), (1, 2)])
def test_a_state_slice_that_is_not_a_plain_slice_is_refused(bad):
    with pytest.raises(BlockDefinitionError, match="slice\\(start, stop\\)") as info:
        Filter("f", state_slice=bad)
    assert info.value.context["port"] == "y"


def test_a_state_slice_of_the_wrong_width_is_refused():
    with pytest.raises(BlockDefinitionError, match="wrong size"):
        Filter("f", state_slice=slice(0, 2))


def test_a_state_slice_outside_the_state_is_refused_when_the_diagram_is_built():
    with pytest.raises(BlockDefinitionError, match="slice of its discrete state") as info:
        held_loop(Filter("f", state_slice=slice(2, 3)))
    assert info.value.context["block"] == "held/f"
    assert "2:3" in info.value.context["found"]


def fed_loop(chain=False):
    """t -> Python block y = 2u (periodic, feedthrough) [-> a second one, y = u + 1] -> gain 3."""
    from blockrc import PythonFunction

    b = DiagramBuilder("fed")
    one, x = b.add(Constant("one", 1.0)), b.add(Integrator("x"))
    f = b.add(PythonFunction("f", lambda t, u: 2 * u, period_s=0.1))
    g = b.add(Gain("g", 3.0))
    b.connect(one.output("y"), x.input("u"))
    b.connect(x.output("y"), f.input("u"))
    last = f
    if chain:
        h = b.add(PythonFunction("h", lambda t, u: u + 1, period_s=0.1))
        b.connect(f.output("y"), h.input("u"))
        last = h
    b.connect(last.output("y"), g.input("u"))
    b.export_output(g.output("y"), "y")
    return b.build()


@pytest.mark.parametrize("chain", [False, True])
def test_a_hit_with_a_non_symbolic_output_that_feeds_through_gives_the_block_by_block_numbers(chain):
    rc = simulate(fed_loop(chain), 1.0, engine="compiled", rtol=1e-12, atol=1e-12)
    ri = simulate(fed_loop(chain), 1.0, engine="interpreted", rtol=1e-12, atol=1e-12)
    k = np.arange(10)
    t = k * 0.1 + 0.05  # between hits: the values held from t_k
    exact = 3 * (2 * k * 0.1 + (1 if chain else 0))
    for r in (rc, ri):
        np.testing.assert_allclose(r.sample("y", t)[:, 0], exact, rtol=0, atol=1e-9)
    assert np.max(np.abs(rc.sample("y", t) - ri.sample("y", t))) < 1e-10


def test_a_non_symbolic_output_with_feedthrough_is_fused_unless_it_feeds_another():
    from blockrc.simulation.evaluation import FusedSystem
    from blockrc.framework.layout import Layout

    for chain, fused in ((False, True), (True, False)):
        d = fed_loop(chain)
        lay = Layout(d.flat, 17)
        made = FusedSystem(d.flat, lay).opaque_hit_fn(frozenset({0}))
        assert (made is not None) is fused
        if fused:
            assert made.inputs is not None and made.known == 0 and made.ports == [[0]]
