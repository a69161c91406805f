"""Drawing diagrams with Graphviz: clusters, leaf labels, timing styles, formats."""

import re

import pytest

from blockrc import Constant, DiagramBuilder, Gain, Integrator, ZeroOrderHold
from blockrc.drawing import DrawingError, DrawingFormatError, render, sample_time_label, timing_label, to_graphviz
from blockrc.framework import Periodic

LEAVES = ("ref", "k", "x", "fast", "monitor")


def nested_diagram():
    """top: ref -> plant(k -> x) -> fast (0.1 s) -> monitor (0.25 s, offset 0.05 s)."""
    p = DiagramBuilder("plant")
    k = p.add(Gain("k", 2.0))
    x = p.add(Integrator("x", [0.0, 0.0]))
    p.connect(k.output("y"), x.input("u"))
    p.export_input(k.input("u"), "u")
    p.export_output(x.output("y"), "y")
    plant = p.build()

    b = DiagramBuilder("top")
    ref = b.add(Constant("ref", [1.0, -1.0]))
    sub = b.add(plant)
    fast = b.add(ZeroOrderHold("fast", 0.1))
    monitor = b.add(ZeroOrderHold("monitor", 0.25, 0.05))
    b.connect(ref.output("y"), sub.input("u"))
    b.connect(sub.output("y"), fast.input("u"))
    b.connect(fast.output("y"), monitor.input("u"))
    b.export_output(monitor.output("y"), "y_monitor")
    return b.build()


@pytest.mark.needs_program("dot")
def test_svg_shows_every_leaf_and_the_subsystem_cluster(tmp_path):
    path = render(nested_diagram(), tmp_path / "top.svg")
    svg = path.read_text()
    assert svg.lstrip().startswith("<?xml") and "<svg" in svg
    texts = set(re.findall(r"<text[^>]*>([^<]*)</text>", svg))
    for name in LEAVES:
        assert name in texts, f"leaf {name!r} is not labelled in the SVG"
    assert "plant" in texts  # the cluster's label
    assert "<title>cluster_top/plant</title>" in svg
    assert {"Gain", "Integrator", "ZeroOrderHold", "Constant"} <= texts


def test_graph_is_left_to_right_with_labelled_typed_nodes():
    source = to_graphviz(nested_diagram()).source
    assert "rankdir=LR" in source
    assert 'subgraph "cluster_top/plant"' in source
    for path in ("top/ref", "top/plant/k", "top/plant/x", "top/fast", "top/monitor"):
        assert f'"{path}" [label=' in source
    assert "periodic 0.1 s" in source
    assert "periodic 0.25 s, offset 0.05 s" in source


def test_edges_name_both_ports_and_show_widths_above_one():
    source = to_graphviz(nested_diagram()).source
    assert '"top/ref" -> "top/plant/u@in" [label="ref.y → plant.u [2]"' in source
    assert '"top/plant/k" -> "top/plant/x" [label="k.y → x.u [2]"' in source
    assert '"top/fast" -> "top/monitor" [label="fast.y → monitor.u [2]"' in source
    assert "penwidth=2.2" in source


def test_scalar_edges_carry_no_width():
    b = DiagramBuilder("scalar")
    c = b.add(Constant("c", 1.0))
    g = b.add(Gain("g", 2.0))
    b.connect(c.output("y"), g.input("u"))
    source = to_graphviz(b.build()).source
    assert '[label="c.y → g.u"]' in source


def test_exported_ports_are_nodes_of_their_subsystem():
    graph = to_graphviz(nested_diagram())
    cluster = graph.source.split('subgraph "cluster_top/plant" {', 1)[1].split("\n\t}", 1)[0]
    assert '"top/plant/u@in" [label="u [2]"' in cluster
    assert '"top/plant/y@out" [label="y [2]"' in cluster
    assert '"top/y_monitor@out" [label="y_monitor [2]"' in graph.source


def test_timing_classes_get_distinct_styles():
    source = to_graphviz(nested_diagram()).source
    styles = {}
    for path in ("top/ref", "top/plant/k", "top/plant/x", "top/fast", "top/monitor"):
        line = next(line for line in source.splitlines() if line.strip().startswith(f'"{path}" ['))
        styles[path] = re.search(r"fillcolor=\"([^\"]+)\"", line).group(1), re.search(r"shape=(\w+)", line).group(1)
    assert len({styles[p] for p in ("top/ref", "top/plant/k", "top/plant/x", "top/fast")}) == 4
    assert styles["top/fast"] != styles["top/monitor"]  # one colour per rate


def test_timing_labels():
    assert sample_time_label(Periodic(0.1)) == "periodic 0.1 s"
    assert sample_time_label(Periodic("1/3")) == "periodic 1/3 s"
    assert timing_label(Integrator("x")) == "continuous"
    assert timing_label(Constant("c", 1.0)) == "constant"
    assert timing_label(Gain("g", 1.0)) == "inherited"


@pytest.mark.parametrize("suffix, magic", [
    pytest.param(".png", b"\x89PNG\r\n\x1a\n", marks=pytest.mark.needs_program("dot")),
    pytest.param(".pdf", b"%PDF", marks=pytest.mark.needs_program("dot")),
    (".dot", b"digraph top"),
])
def test_format_follows_the_suffix(tmp_path, suffix, magic):
    path = render(nested_diagram(), tmp_path / "sub" / f"drawing{suffix}")
    assert path.read_bytes().startswith(magic)


def test_unknown_suffix_is_refused(tmp_path):
    with pytest.raises(DrawingFormatError, match=r"(?s)unknown drawing format.*\.svg.*found: '\.jpeg'"):
        render(nested_diagram(), tmp_path / "drawing.jpeg")


def test_missing_dot_program_is_reported(tmp_path, monkeypatch):
    monkeypatch.setenv("PATH", str(tmp_path))
    with pytest.raises(DrawingError, match=r"(?s)'dot' program was not found.*apt-get install graphviz"):
        render(nested_diagram(), tmp_path / "drawing.svg")


@pytest.mark.needs_program("dot")
def test_png_of_a_long_diagram_is_screen_sized(tmp_path):
    """The paper's Fig. 2 loop is a long chain: its PNG is laid out top to bottom and fits 2400 px."""
    import importlib.util
    from pathlib import Path

    from PIL import Image

    spec = importlib.util.spec_from_file_location("fig2", Path(__file__).resolve().parents[1] / "models" / "fig2_rc.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    diagram = module.build()
    width, height = Image.open(render(diagram, tmp_path / "fig2.png")).size
    assert max(width, height) <= 2400 and width <= 2.5 * height
    assert min(width, height) > 800  # not shrunk to an unreadable thumbnail
    assert "rankdir=LR" in to_graphviz(diagram).source  # SVG and PDF keep the left-to-right layout (zoomable)
