"""Drawing diagrams with Graphviz.

:func:`to_graphviz` turns a built :class:`~blockrc.framework.diagram.Diagram` into
a :class:`graphviz.Digraph`, laid out left to right:

* every subsystem is a cluster labelled with its name;
* every leaf block is a node labelled with its name, its block type and its
  timing; shape and colour show the timing class (continuous, periodic -- one
  colour per distinct rate --, inherited, constant);
* every wire is an edge labelled ``src.port → dst.port``, with the signal width
  when it is larger than one (and a thicker line);
* exported ports are small nodes: inputs on the left, outputs on the right of
  their subsystem's cluster (or of the whole drawing for the top diagram).

:func:`render` writes the drawing to a file; the format follows the suffix
(``.svg``, ``.png``, ``.pdf``, or ``.dot``/``.gv`` for the Graphviz source).
Rendering needs the Graphviz ``dot`` program (Debian package ``graphviz``).

Examples
--------
>>> from blockrc import DiagramBuilder, Constant, Gain
>>> b = DiagramBuilder("demo")
>>> c = b.add(Constant("c", 2.0))
>>> g = b.add(Gain("g", 3.0))
>>> b.connect(c.output("y"), g.input("u"))
>>> b.export_output(g.output("y"), "y")
'y'
>>> graph = to_graphviz(b.build())
>>> "demo/g" in graph.source
True
"""

from __future__ import annotations

import html
from fractions import Fraction
from pathlib import Path
from typing import Union

import graphviz

from .errors import BlockrcError
from .framework.block import Block, LeafBlock
from .framework.diagram import Diagram
from .framework.flat import FlatSystem, classify
from .framework.ports import PortRef
from .framework.sample_time import Periodic, SampleTime

__all__ = ["DrawingError", "DrawingFormatError", "FORMATS", "render", "sample_time_label", "timing_label", "to_graphviz"]

#: File suffixes :func:`render` understands, and the Graphviz format of each.
FORMATS = {".svg": "svg", ".png": "png", ".pdf": "pdf", ".dot": "dot", ".gv": "dot"}

_FONT = "Helvetica"

#: Node style per timing class (periodic fill colours come from _RATE_COLOURS).
_STYLE = {
    "continuous": {"shape": "box", "style": "rounded,filled", "fillcolor": "#cfe2f3", "color": "#3d6b99"},
    "periodic": {"shape": "box", "style": "filled", "color": "#9c5a00", "penwidth": "1.6"},
    "inherited": {"shape": "ellipse", "style": "filled", "fillcolor": "#ffffff", "color": "#555555"},
    "constant": {"shape": "box", "style": "filled,dashed", "fillcolor": "#eeeeee", "color": "#777777"},
}
_RATE_COLOURS = ("#fce5cd", "#d9ead3", "#f4cccc", "#fff2cc", "#d9d2e9", "#ead1dc", "#d0e0e3")
_PORT_STYLE = {
    "shape": "box",
    "style": "rounded,filled",
    "fillcolor": "#ffffff",
    "color": "#444444",
    "fontsize": "9",
    "height": "0.2",
    "width": "0.3",
    "margin": "0.04,0.02",
}


class DrawingError(BlockrcError, RuntimeError):
    """Graphviz could not render a drawing (``dot`` missing or failing)."""


class DrawingFormatError(BlockrcError, ValueError):
    """The output file's suffix names no known drawing format."""


def _seconds(value: Fraction) -> str:
    """A time in seconds as a short decimal (exact rationals as ``num/den``)."""
    as_float = float(value)
    if Fraction(repr(as_float)) == value:
        return f"{as_float:g}"
    return str(value)


def sample_time_label(sample_time: SampleTime) -> str:
    """A short label of a sample time: ``"periodic 0.1 s"``, ``"continuous"``, ...

    Examples
    --------
    >>> from blockrc import Periodic
    >>> sample_time_label(Periodic(0.25, 0.05))
    'periodic 0.25 s, offset 0.05 s'
    """
    if not isinstance(sample_time, Periodic):
        return str(sample_time)
    label = f"periodic {_seconds(sample_time.period)} s"
    if sample_time.offset:
        label += f", offset {_seconds(sample_time.offset)} s"
    return label


def timing_label(block: Block) -> str:
    """The :func:`sample_time_label` of a block (a subsystem: ``"inherited"``).

    Examples
    --------
    >>> from blockrc import Integrator
    >>> timing_label(Integrator("x"))
    'continuous'
    """
    if classify(block) == "periodic":
        return sample_time_label(block.sample_time)  # type: ignore[attr-defined]
    return classify(block)


def to_graphviz(diagram: Diagram, *, edge_labels: bool = True) -> graphviz.Digraph:
    """A Graphviz drawing of ``diagram``, laid out left to right.

    Parameters
    ----------
    diagram : Diagram
        A built diagram.
    edge_labels : bool
        Label every wire with ``src.port → dst.port`` (and its width when > 1).

    Returns
    -------
    graphviz.Digraph
        Node ids are full block paths (``top/sub/leaf``); exported ports are
        ``path/port@in`` and ``path/port@out``.
    """
    return _Drawer(diagram, edge_labels).graph


def render(diagram: Diagram, path: Union[str, Path], *, edge_labels: bool = True) -> Path:
    """Draw ``diagram`` into ``path``; the suffix chooses the format.

    Parameters
    ----------
    diagram : Diagram
        A built diagram.
    path : str or Path
        Output file: ``.svg``, ``.png``, ``.pdf``, or ``.dot``/``.gv`` (source).
    edge_labels : bool
        See :func:`to_graphviz`.

    Returns
    -------
    Path
        The file written (parent folders are created).

    Raises
    ------
    DrawingFormatError
        Unknown suffix.
    DrawingError
        Graphviz's ``dot`` is missing or failed.
    """
    path = Path(path)
    fmt = FORMATS.get(path.suffix.lower())
    if fmt is None:
        raise DrawingFormatError(
            "unknown drawing format",
            file=str(path),
            expected=f"a file name ending in one of {', '.join(FORMATS)}",
            found=repr(path.suffix or "no suffix"),
        )
    graph = to_graphviz(diagram, edge_labels=edge_labels)
    if fmt == "dot":
        data = graph.source.encode()
    else:
        try:
            if fmt in RASTER_FORMATS:
                _fit_raster(graph)
            data = graph.pipe(format=fmt)
        except graphviz.ExecutableNotFound as exc:
            raise DrawingError(
                "the Graphviz 'dot' program was not found",
                file=str(path),
                hint="install Graphviz (Debian/Ubuntu: apt-get install graphviz), or write .dot and render it elsewhere",
            ) from exc
        except graphviz.CalledProcessError as exc:
            stderr = exc.stderr.decode(errors="replace").strip() if isinstance(exc.stderr, bytes) else str(exc.stderr)
            raise DrawingError("Graphviz failed to render the drawing", file=str(path), found=stderr[:400]) from exc
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(data)
    return path


#: Formats drawn in pixels, which get a screen-sized layout (:func:`_fit_raster`).
RASTER_FORMATS = ("png",)
#: Largest width and height of a raster drawing [px] (at ``RASTER_DPI``).
MAX_RASTER_PX = 2400
RASTER_DPI = 96
#: A left-to-right layout wider than this many times its height is drawn top to bottom.
MAX_ASPECT = 2.5


def _layout_size_in(graph: graphviz.Digraph) -> tuple[float, float]:
    """Width and height [in] of Graphviz's layout (the first line of its ``plain`` output)."""
    first = graph.pipe(format="plain").decode(errors="replace").splitlines()[0].split()
    return float(first[2]), float(first[3])


def _fit_raster(graph: graphviz.Digraph) -> None:
    """Make a pixel drawing readable on a screen: not a long strip, at most ``MAX_RASTER_PX`` a side.

    A left-to-right layout much wider than tall (a long chain of blocks) is laid
    out top to bottom instead; a drawing still larger than the limit is scaled down
    to it (``size``), text included, which stays legible at these sizes.
    """
    width, height = _layout_size_in(graph)
    if width > MAX_ASPECT * height:
        graph.graph_attr["rankdir"] = "TB"
    side = MAX_RASTER_PX / RASTER_DPI
    graph.graph_attr.update(dpi=str(RASTER_DPI), size=f"{side:g},{side:g}")


class _Drawer:
    """Walks a diagram once and fills a Digraph."""

    def __init__(self, diagram: Diagram, edge_labels: bool) -> None:
        self.flat: FlatSystem = diagram.flat
        self.edge_labels = edge_labels
        self.graph = graphviz.Digraph(
            name=diagram.name,
            graph_attr={
                "rankdir": "LR",
                "label": diagram.name,
                "labelloc": "t",
                "fontname": _FONT,
                "fontsize": "14",
                "nodesep": "0.35",
                "ranksep": "0.6",
                "newrank": "true",
            },
            node_attr={"fontname": _FONT, "fontsize": "11"},
            edge_attr={"fontname": _FONT, "fontsize": "9", "color": "#333333", "arrowsize": "0.7"},
        )
        self._draw(diagram, diagram.name, self.graph, top=True)

    # ------------------------------------------------------------ node ids
    @staticmethod
    def _port_node(path: str, port: str, kind: str) -> str:
        return f"{path}/{port}@{kind}"

    def _source_node(self, ref: PortRef, prefix: str) -> str:
        path = f"{prefix}/{ref.block.name}"
        if isinstance(ref.block, Diagram):
            return self._port_node(path, ref.name, "out")
        return path

    def _destination_node(self, ref: PortRef, prefix: str) -> str:
        path = f"{prefix}/{ref.block.name}"
        if isinstance(ref.block, Diagram):
            return self._port_node(path, ref.name, "in")
        return path

    def _source_width(self, ref: PortRef, prefix: str) -> int:
        """Width of the signal leaving ``ref`` (resolved down to a leaf port)."""
        path = f"{prefix}/{ref.block.name}"
        if isinstance(ref.block, Diagram):
            return self._source_width(ref.block.exported_outputs[ref.name], path)
        leaf = self.flat.leaf(path)
        return leaf.output_widths[leaf.block.output_names.index(ref.name)]

    def _destination_width(self, ref: PortRef, prefix: str) -> int:
        """Width of the signal entering ``ref`` (resolved down to a leaf port)."""
        path = f"{prefix}/{ref.block.name}"
        if isinstance(ref.block, Diagram):
            return self._destination_width(ref.block.exported_inputs[ref.name][0], path)
        leaf = self.flat.leaf(path)
        return leaf.input_widths[leaf.block.input_names.index(ref.name)]

    # ------------------------------------------------------------ drawing
    def _draw(self, diagram: Diagram, path: str, graph: graphviz.Digraph, top: bool) -> None:
        for child in diagram.blocks:
            child_path = f"{path}/{child.name}"
            if isinstance(child, Diagram):
                cluster = graphviz.Digraph(
                    name=f"cluster_{child_path}",
                    graph_attr={
                        "label": child.name,
                        "labeljust": "l",
                        "style": "rounded",
                        "color": "#888888",
                        "fontname": _FONT,
                        "fontsize": "12",
                    },
                )
                self._draw(child, child_path, cluster, top=False)
                graph.subgraph(cluster)
            else:
                assert isinstance(child, LeafBlock)
                self._leaf(graph, child, child_path)
        self._exported_ports(diagram, path, graph, top)
        for c in diagram.connections:
            width = self._source_width(c.source, path)
            self._edge(
                graph,
                self._source_node(c.source, path),
                self._destination_node(c.destination, path),
                f"{c.source.block.name}.{c.source.name} → {c.destination.block.name}.{c.destination.name}",
                width,
            )

    def _leaf(self, graph: graphviz.Digraph, block: LeafBlock, path: str) -> None:
        kind = classify(block)
        attrs = dict(_STYLE[kind])
        if kind == "periodic":
            leaf = self.flat.leaf(path)
            attrs["fillcolor"] = _RATE_COLOURS[(leaf.rate or 0) % len(_RATE_COLOURS)]
        label = (
            f"<<b>{html.escape(block.name)}</b>"
            f"<br/><font point-size=\"9\">{html.escape(type(block).__name__)}</font>"
            f"<br/><font point-size=\"8\" color=\"#555555\">{html.escape(timing_label(block))}</font>>"
        )
        graph.node(path, label=label, tooltip=path, **attrs)

    def _exported_ports(self, diagram: Diagram, path: str, graph: graphviz.Digraph, top: bool) -> None:
        inputs = graphviz.Digraph(name=f"{path}@inputs", graph_attr={"rank": "min" if top else "same"})
        for name, refs in diagram.exported_inputs.items():
            node = self._port_node(path, name, "in")
            width = self.flat.external_inputs[name].width if top else self._destination_width(refs[0], path)
            label = name if width == 1 else f"{name} [{width}]"
            inputs.node(node, label=label, tooltip=f"input {path}.{name}", **_PORT_STYLE)
            for ref in refs:
                self._edge(graph, node, self._destination_node(ref, path), f"{name} → {ref.block.name}.{ref.name}", width)
        outputs = graphviz.Digraph(name=f"{path}@outputs", graph_attr={"rank": "max" if top else "same"})
        for name, ref in diagram.exported_outputs.items():
            node = self._port_node(path, name, "out")
            width = self._source_width(ref, path)
            label = name if width == 1 else f"{name} [{width}]"
            outputs.node(node, label=label, tooltip=f"output {path}.{name}", **_PORT_STYLE)
            self._edge(graph, self._source_node(ref, path), node, f"{ref.block.name}.{ref.name} → {name}", width)
        if diagram.exported_inputs:
            graph.subgraph(inputs)
        if diagram.exported_outputs:
            graph.subgraph(outputs)

    def _edge(self, graph: graphviz.Digraph, tail: str, head: str, label: str, width: int) -> None:
        attrs: dict[str, str] = {}
        if width > 1:
            attrs["penwidth"] = "2.2"
            label = f"{label} [{width}]"
        if self.edge_labels:
            attrs["label"] = label
        else:
            attrs["tooltip"] = label
        graph.edge(tail, head, **attrs)
