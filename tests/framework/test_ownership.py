"""A leaf block belongs to one builder and is immutable once its diagram is built."""

import numpy as np
import pytest

from blockrc import Constant, DiagramBuilder, Gain, LeafBlock, Simulator, simulate
from blockrc.errors import BlockOwnershipError, FrozenBlockError


def built(block):
    b = DiagramBuilder("a")
    b.add(block)
    b.export_output(block.output("y"), "y")
    return b.build()


def test_declare_after_build_is_refused_and_changes_nothing():
    c = Constant("c", 2.0)
    d = built(c)
    with pytest.raises(FrozenBlockError, match=r"(?s)cannot declare parameter.*block: c.*owned by diagram 'a'"):
        c.declare_parameter("value", 5.0)
    with pytest.raises(FrozenBlockError, match="cannot declare output"):
        c.declare_output("z", lambda t, x, u, p: 5.0)
    assert simulate(d, 0.0)["y"][-1, 0] == 2.0


def test_a_block_belongs_to_one_builder():
    g = Gain("g", 2.0)
    DiagramBuilder("first").add(g)
    with pytest.raises(BlockOwnershipError, match=r"(?s)another diagram builder.*block: g.*added to 'first'"):
        DiagramBuilder("second").add(g)


def test_a_transform_of_a_built_diagram_may_reuse_its_blocks():
    c = Constant("c", 3.0)
    d = built(c)
    b = DiagramBuilder("copy", derived_from=d)
    b.add(c)
    b.export_output(c.output("y"), "y")
    assert simulate(b.build(), 0.0)["y"][-1, 0] == 3.0


class Opened(LeafBlock):
    """A block with a run resource that records its life."""

    log: list = []

    def __init__(self, name, fail_at=None):
        super().__init__(name, symbolic=False)
        self.declare_periodic_update(0.1)
        self.declare_output("y", lambda t, x, u, p: self._value(t, x), depends_on=())
        self.declare_run_resource(lambda t0, p: self._open(t0), lambda h: Opened.log.append(("close", h)))
        self.fail_at = fail_at

    def _open(self, t0):
        handle = f"h{len(Opened.log)}"
        Opened.log.append(("open", handle))
        return handle

    def _value(self, t, x):
        assert x.resource is not None
        if self.fail_at is not None and t >= self.fail_at:
            raise ValueError("boom")
        return np.array([1.0])


def test_run_resources_open_once_and_close_once_on_end_failure_and_close():
    Opened.log.clear()
    d = built(Opened("r"))
    simulate(d, 1.0)
    assert [k for k, _ in Opened.log] == ["open", "close"]
    Opened.log.clear()
    with pytest.raises(Exception, match="boom"):
        simulate(built(Opened("r", fail_at=0.5)), 1.0)
    assert [k for k, _ in Opened.log] == ["open", "close"]
    Opened.log.clear()
    with Simulator(d) as sim:
        sim.advance_to(0.3)
        sim.advance_to(0.6)
        assert [k for k, _ in Opened.log] == ["open"]
    assert [k for k, _ in Opened.log] == ["open", "close"]
    sim.close()  # idempotent
    assert len(Opened.log) == 2


def test_two_runs_get_their_own_resources():
    Opened.log.clear()
    d = built(Opened("r"))
    with Simulator(d) as a, Simulator(d) as b:
        a.advance_to(0.2)
        b.advance_to(0.2)
        handles = [h for k, h in Opened.log if k == "open"]
        assert len(set(handles)) == 2
