"""Diagram building: wiring, subsystems, validation errors."""

import pytest

from blockrc import Constant, DiagramBuilder, Gain, Integrator, ZeroOrderHold
from blockrc.errors import (
    AlgebraicLoopError,
    DiagramError,
    DuplicateNameError,
    FanInError,
    ShapeMismatchError,
    UnconnectedInputError,
    UnknownPortError,
)


def chain(name="sub"):
    b = DiagramBuilder(name)
    g = b.add(Gain("g", 2.0))
    i = b.add(Integrator("i"))
    b.connect(g.output("y"), i.input("u"))
    b.export_input(g.input("u"), "u")
    b.export_output(i.output("y"), "y")
    return b.build()


def test_subsystem_paths_are_hierarchical():
    b = DiagramBuilder("top")
    c = b.add(Constant("c", 1.0))
    s = b.add(chain("sub"))
    b.connect(c.output("y"), s.input("u"))
    b.export_output(s.output("y"), "y")
    d = b.build()
    assert [leaf.path for leaf in d.flat.leaves] == ["top/c", "top/sub/g", "top/sub/i"]
    assert d.block("sub/g").name == "g"
    assert d.flat.signal("y").name == "top/sub/i.y"


def test_string_port_references():
    b = DiagramBuilder("top")
    b.add(Constant("c", 1.0))
    b.add(Integrator("i"))
    b.connect("c.y", "i.u")
    assert len(b.build().connections) == 1


def test_fan_out_is_allowed():
    b = DiagramBuilder("top")
    c = b.add(Constant("c", 1.0))
    i1 = b.add(Integrator("i1"))
    i2 = b.add(Integrator("i2"))
    b.connect(c.output("y"), i1.input("u"))
    b.connect(c.output("y"), i2.input("u"))
    b.build()


def test_diagram_is_immutable():
    d = chain()
    with pytest.raises(AttributeError, match="immutable"):
        d.name = "other"


def test_unconnected_input_names_block_and_port():
    b = DiagramBuilder("top")
    b.add(Integrator("i"))
    with pytest.raises(UnconnectedInputError, match=r"(?s)not connected.*block: top/i.*port: u"):
        b.build()


def test_fan_in_is_an_error():
    b = DiagramBuilder("top")
    c1 = b.add(Constant("c1", 1.0))
    c2 = b.add(Constant("c2", 1.0))
    i = b.add(Integrator("i"))
    b.connect(c1.output("y"), i.input("u"))
    with pytest.raises(FanInError, match=r"(?s)fan-in.*top/i.*port: u.*c1.y and c2.y"):
        b.connect(c2.output("y"), i.input("u"))


def test_duplicate_names():
    b = DiagramBuilder("top")
    b.add(Constant("c", 1.0))
    with pytest.raises(DuplicateNameError, match=r"(?s)same name.*top/c"):
        b.add(Constant("c", 2.0))


def test_unknown_port():
    c = Constant("c", 1.0)
    with pytest.raises(UnknownPortError, match=r"(?s)no such output port.*block: c.*port: z.*\['y'\]"):
        c.output("z")
    b = DiagramBuilder("top")
    b.add(c)
    with pytest.raises(UnknownPortError, match="no block of this name"):
        b.connect("nothere.y", "c.u")


def test_wrong_direction():
    b = DiagramBuilder("top")
    c = b.add(Constant("c", 1.0))
    i = b.add(Integrator("i"))
    with pytest.raises(DiagramError, match="wrong port direction"):
        b.connect(i.input("u"), c.output("y"))


def test_block_not_added():
    b = DiagramBuilder("top")
    c = Constant("c", 1.0)
    i = b.add(Integrator("i"))
    with pytest.raises(DiagramError, match="add\\(\\) it first"):
        b.connect(c.output("y"), i.input("u"))


def test_shape_mismatch_names_widths():
    b = DiagramBuilder("top")
    c = b.add(Constant("c", [1.0, 2.0, 3.0]))
    i = b.add(Integrator("i", [0.0, 0.0]))
    b.connect(c.output("y"), i.input("u"))
    with pytest.raises(ShapeMismatchError, match=r"(?s)block: top/i.*port: u.*expected: width 2.*found: width 3 from top/c.y"):
        b.build()


def test_widths_are_inferred_through_inherited_blocks():
    b = DiagramBuilder("top")
    c = b.add(Constant("c", [1.0, 2.0, 3.0]))
    g = b.add(Gain("g", 2.0))
    z = b.add(ZeroOrderHold("z", 0.1))
    b.connect(c.output("y"), g.input("u"))
    b.connect(g.output("y"), z.input("u"))
    d = b.build()
    assert d.flat.signal("z.y").width == 3


def test_algebraic_loop_prints_the_cycle():
    b = DiagramBuilder("top")
    g1 = b.add(Gain("g1", 0.5, width=1))
    g2 = b.add(Gain("g2", 0.5, width=1))
    b.connect(g1.output("y"), g2.input("u"))
    b.connect(g2.output("y"), g1.input("u"))
    with pytest.raises(AlgebraicLoopError) as info:
        b.build()
    text = str(info.value)
    assert "algebraic loop" in text
    assert "top/g1.y -> top/g2.u -> top/g2.y" in text
    assert "top/g2.y -> top/g1.u -> top/g1.y" in text


def test_loop_broken_by_integrator_is_fine():
    b = DiagramBuilder("top")
    g = b.add(Gain("g", -1.0, width=1))
    i = b.add(Integrator("i", 1.0))
    b.connect(g.output("y"), i.input("u"))
    b.connect(i.output("y"), g.input("u"))
    b.build()


def test_loop_through_subsystem_boundary_is_found():
    inner = DiagramBuilder("inner")
    g = inner.add(Gain("g", 1.0, width=1))
    inner.export_input(g.input("u"), "u")
    inner.export_output(g.output("y"), "y")
    sub = inner.build()
    b = DiagramBuilder("top")
    s = b.add(sub)
    g2 = b.add(Gain("g2", 1.0, width=1))
    b.connect(s.output("y"), g2.input("u"))
    b.connect(g2.output("y"), s.input("u"))
    with pytest.raises(AlgebraicLoopError, match="top/inner/g.y"):
        b.build()


def test_builder_cannot_be_reused():
    b = DiagramBuilder("top")
    b.add(Constant("c", 1.0))
    b.build()
    with pytest.raises(DiagramError, match="already built"):
        b.add(Constant("d", 1.0))


def test_bad_names():
    with pytest.raises(DiagramError, match="invalid block name"):
        Constant("a/b", 1.0)
    with pytest.raises(DiagramError, match="invalid diagram name"):
        DiagramBuilder("1x")


# ------------------------------------------------------------ deep nesting
def nested(depth):
    """A gain inside ``depth`` levels of subsystems, fed by a constant; exported output y = 3."""
    b = DiagramBuilder("level0")
    g = b.add(Gain("g", 3.0))
    b.export_input(g.input("u"), "u")
    b.export_output(g.output("y"), "y")
    inner = b.build()
    for level in range(1, depth):
        b = DiagramBuilder(f"level{level}")
        s = b.add(inner)
        b.export_input(s.input("u"), "u")
        b.export_output(s.output("y"), "y")
        inner = b.build()
    b = DiagramBuilder("top")
    c = b.add(Constant("c", 1.0))
    s = b.add(inner)
    b.connect(c.output("y"), s.input("u"))
    b.export_output(s.output("y"), "y")
    return b.build()


@pytest.mark.timeout(120)
def test_subsystems_nested_deeper_than_the_recursion_limit_build_and_run():
    import sys

    from blockrc import simulate

    depth = 2000
    assert depth > sys.getrecursionlimit()
    d = nested(depth)
    flat = d.flat
    assert [leaf.path.count("/") for leaf in flat.leaves] == [1, depth + 1]
    assert flat.leaves[1].path == "top/" + "/".join(f"level{k}" for k in reversed(range(depth))) + "/g"
    result = simulate(d, 0.1)
    assert result["y"][-1] == pytest.approx(3.0)


def test_leaf_order_follows_the_order_blocks_were_added():
    b = DiagramBuilder("inner")
    g = b.add(Gain("a", 1.0))
    b.export_input(g.input("u"), "u")
    b.export_output(g.output("y"), "y")
    inner = b.build()
    b = DiagramBuilder("top")
    first = b.add(Constant("first", 1.0))
    sub = b.add(inner)
    last = b.add(Gain("last", 2.0))
    b.connect(first.output("y"), sub.input("u"))
    b.connect(sub.output("y"), last.input("u"))
    b.export_output(last.output("y"), "y")
    assert [leaf.path for leaf in b.build().flat.leaves] == ["top/first", "top/inner/a", "top/last"]


# ------------------------------------------------------------ unknown signals
@pytest.mark.parametrize("name, block", [("nope", None), ("", None), ("nope.y", None), ("top/c.z", "top/c"),
                                         ("c.z", "top/c")])
def test_an_unknown_signal_names_the_name_asked_for(name, block):
    from blockrc import simulate

    d = nested(2)
    for lookup in (d.flat.signal, simulate(d, 0.1).__getitem__):
        with pytest.raises(DiagramError, match="unknown signal") as info:
            lookup(name)
        ctx = info.value.context
        assert ctx["signal"] == repr(name) and ctx.get("block") == block
        assert ctx["outputs"] == "y" and "top/c.y" in ctx["block_outputs"]
        assert "block: \n" not in str(info.value) + "\n"
