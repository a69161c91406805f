"""The flattened view of a diagram: leaves with full paths, resolved wires and widths.

Built once per diagram (``diagram.flat``). It resolves subsystem boundaries, infers
port widths, checks feedthrough for algebraic loops (networkx) and fixes the order
in which output ports are evaluated.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Optional, Union, cast

import networkx as nx

from ..errors import AlgebraicLoopError, BlockDefinitionError, DiagramError, ShapeMismatchError
from .block import Block, LeafBlock
from .ports import PortRef, SameAs
from .sample_time import ConstantSampleTime, Continuous, Inherited, Periodic, TickClock

if TYPE_CHECKING:
    from .diagram import Diagram

#: A leaf port: (leaf index, port index).
LeafPort = tuple[int, int]


@dataclass
class Leaf:
    """A leaf block at its place in the hierarchy."""

    index: int
    path: str
    block: LeafBlock
    input_widths: list[int] = field(default_factory=list)
    output_widths: list[int] = field(default_factory=list)
    #: Global signal id of each output port.
    output_signals: list[int] = field(default_factory=list)
    #: Global signal id feeding each input port (regular inputs only).
    input_signals: list[int] = field(default_factory=list)
    #: Index into FlatSystem.rates, or None if not periodic.
    rate: Optional[int] = None
    #: Number of elements of each declared witness.
    witness_widths: list[int] = field(default_factory=list)

    @property
    def is_periodic(self) -> bool:
        return self.rate is not None


@dataclass(frozen=True)
class Signal:
    """One output port of one leaf: a named signal of the diagram."""

    id: int
    leaf: int
    port: int
    name: str  # "path.port"
    width: int


@dataclass(frozen=True)
class ExternalInput:
    """An exported input of the top diagram: fixed per context, feeds leaf inputs."""

    name: str
    width: int
    destinations: tuple[LeafPort, ...]
    signal: int


class FlatSystem:
    """Flattened, validated, sorted form of a :class:`Diagram`.

    Attributes
    ----------
    leaves : list of Leaf
        Every leaf block with its full path (``top/sub/leaf``).
    signals : list of Signal
        Every output port (and external input), with its global id.
    order : list of int
        Signal ids in an order where each output comes after the outputs it
        depends on directly (feedthrough); external inputs first.
    rates : tuple of Periodic
        The distinct periodic sample times.
    clock : TickClock
        Integer-tick clock of those rates.
    """

    def __init__(self, diagram: "Diagram", lenient: bool = False) -> None:
        self.diagram = diagram
        self.lenient = lenient
        self.leaves: list[Leaf] = []
        self._by_path: dict[str, Leaf] = {}
        self._wires: list[tuple[LeafPort, LeafPort]] = []  # (leaf out) -> (leaf in)
        self._flatten(diagram, diagram.name)
        self._external_refs: dict[str, list[LeafPort]] = {
            name: [d for ref in refs for d in self._resolve_destination(ref, diagram.name)]
            for name, refs in diagram.exported_inputs.items()
        }
        self._resolve_widths()
        self._number_signals()
        self._sort()
        rates = [leaf.block.sample_time for leaf in self.leaves if isinstance(leaf.block.sample_time, Periodic)]
        self.rates: tuple[Periodic, ...] = tuple(dict.fromkeys(rates))
        for leaf in self.leaves:
            st = leaf.block.sample_time
            if isinstance(st, Periodic):
                leaf.rate = self.rates.index(st)
        self.clock = TickClock(self.rates)
        self.outputs: dict[str, int] = {
            name: self._signal_of_source(ref, diagram.name) for name, ref in diagram.exported_outputs.items()
        }

    # ------------------------------------------------------------ queries
    def leaf(self, path: str) -> Leaf:
        """The leaf at full path ``path`` (the top diagram's name may be omitted)."""
        leaf = self._find_leaf(path)
        if leaf is None:
            raise DiagramError("no leaf block at this path", block=repr(path),
                               expected=f"one of {list(self._by_path)[:8]} ...")
        return leaf

    def _find_leaf(self, path: str) -> Optional[Leaf]:
        return self._by_path.get(path) or self._by_path.get(f"{self.diagram.name}/{path}")

    def signal(self, name: str) -> Signal:
        """The signal named ``"path.port"`` (top name optional) or an exported output name."""
        if name in self.outputs:
            return self.signals[self.outputs[name]]
        path, _, port = name.rpartition(".")
        leaf = self._find_leaf(path) if path else None
        if leaf is None or port not in leaf.block.output_names:
            raise DiagramError(
                "unknown signal", signal=repr(name),
                block=None if leaf is None else leaf.path,
                expected="an exported output or a block output 'path.port'"
                + ("" if leaf is None else f" with port one of {list(leaf.block.output_names)}"),
                outputs=", ".join(self.outputs) or "none",
                block_outputs=", ".join(s.name for s in self.signals[:8] if s.leaf >= 0)
                + (" ..." if len(self.signals) > 8 else ""),
            )
        return self.signals[leaf.output_signals[leaf.block.output_names.index(port)]]

    @property
    def total_width(self) -> int:
        """Sum of all signal widths."""
        return sum(s.width for s in self.signals)

    # ------------------------------------------------------------ flattening
    def _flatten(self, diagram: "Diagram", prefix: str) -> None:
        # An explicit stack, not recursion: subsystems may nest deeper than Python's
        # stack. Leaves and wires come out in the order of a depth-first walk.
        from .diagram import Diagram

        stack = [(diagram, prefix, iter(diagram.blocks))]
        while stack:
            node, node_path, children = stack[-1]
            child = next(children, None)
            if child is None:
                stack.pop()
                for c in node.connections:
                    src = self._resolve_source(c.source, node_path)
                    for dst in self._resolve_destination(c.destination, node_path):
                        self._wires.append((src, dst))
            elif isinstance(child, Diagram):
                path = f"{node_path}/{child.name}"
                stack.append((child, path, iter(child.blocks)))
            else:
                path = f"{node_path}/{child.name}"
                leaf = Leaf(len(self.leaves), path, child)  # type: ignore[arg-type]
                self.leaves.append(leaf)
                self._by_path[path] = leaf

    def _resolve_source(self, ref: PortRef, prefix: str) -> LeafPort:
        from .diagram import Diagram

        path = f"{prefix}/{ref.block.name}"
        while isinstance(ref.block, Diagram):
            ref = ref.block.exported_outputs[ref.name]
            path = f"{path}/{ref.block.name}"
        leaf = self._by_path[path]
        return (leaf.index, leaf.block.output_names.index(ref.name))

    def _resolve_destination(self, ref: PortRef, prefix: str) -> list[LeafPort]:
        from .diagram import Diagram

        found: list[LeafPort] = []
        pending = [(ref, f"{prefix}/{ref.block.name}")]
        while pending:
            ref, path = pending.pop()
            if isinstance(ref.block, Diagram):
                inner = ref.block.exported_inputs[ref.name]
                pending.extend((r, f"{path}/{r.block.name}") for r in reversed(inner))
                continue
            leaf = self._by_path[path]
            found.append((leaf.index, leaf.block.input_names.index(ref.name)))
        return found

    def _signal_of_source(self, ref: PortRef, prefix: str) -> int:
        li, pi = self._resolve_source(ref, prefix)
        return self.leaves[li].output_signals[pi]

    # ------------------------------------------------------------ widths
    def _resolve_widths(self) -> None:
        src_of: dict[LeafPort, Union[LeafPort, str]] = {dst: src for src, dst in self._wires}
        for name, dsts in self._external_refs.items():
            for d in dsts:
                src_of[d] = name
        in_w: dict[LeafPort, Optional[int]] = {}
        out_w: dict[LeafPort, Optional[int]] = {}
        for leaf in self.leaves:
            for p in leaf.block.inputs:
                in_w[(leaf.index, p.index)] = p.width
            for op in leaf.block.outputs:
                out_w[(leaf.index, op.index)] = op.width if isinstance(op.width, int) else None
        ext_w: dict[str, Optional[int]] = {}
        for name, dsts in self._external_refs.items():
            known = {in_w[d] for d in dsts if in_w[d] is not None}
            if len(known) > 1:
                raise ShapeMismatchError(
                    "exported input feeds ports of different widths", block=self.diagram.name, port=name, found=sorted(known)
                )
            ext_w[name] = known.pop() if known else None
        # propagate known widths along wires and SameAs outputs (a worklist: linear in the size)
        consumers: dict[Union[LeafPort, str], list[LeafPort]] = {}
        for dst, src in src_of.items():
            consumers.setdefault(src, []).append(dst)
        same_as: dict[LeafPort, list[LeafPort]] = {}
        for leaf in self.leaves:
            names = leaf.block.input_names
            for op in leaf.block.outputs:
                if isinstance(op.width, SameAs):
                    same_as.setdefault((leaf.index, names.index(op.width.input_name)), []).append((leaf.index, op.index))
        queue: list[Union[LeafPort, str, tuple[str, LeafPort]]] = [k for k, w in out_w.items() if w is not None]
        queue += [n for n, w in ext_w.items() if w is not None]
        queue += [("in", k) for k, w in in_w.items() if w is not None]
        while queue:
            item = queue.pop()
            if isinstance(item, tuple) and item and item[0] == "in":
                dst = item[1]
                for out in same_as.get(dst, ()):
                    if out_w[out] is None:
                        out_w[out] = in_w[dst]
                        queue.append(out)
                feeder = src_of.get(dst)
                if isinstance(feeder, str) and ext_w[feeder] is None:
                    ext_w[feeder] = in_w[dst]
                    queue.append(feeder)
                continue
            node = cast(Union[LeafPort, str], item)  # an output port or an exported input
            w_src = ext_w[node] if isinstance(node, str) else out_w[node]
            for dst in consumers.get(node, ()):
                w_dst = in_w[dst]
                if w_dst is None:
                    in_w[dst] = w_src
                    queue.append(("in", dst))
                elif w_dst != w_src:
                    leaf = self.leaves[dst[0]]
                    raise ShapeMismatchError(
                        "signal width does not match the input port",
                        block=leaf.path,
                        port=leaf.block.inputs[dst[1]].name,
                        expected=f"width {w_dst}",
                        found=f"width {w_src} from {self._describe_source(node)}",
                    )
        for leaf in self.leaves:
            for p in leaf.block.inputs:
                w = in_w[(leaf.index, p.index)]
                if w is None and self.lenient:
                    w = 0
                elif w is None:
                    raise ShapeMismatchError("cannot infer the width of an input port", block=leaf.path, port=p.name,
                                             hint="give the width explicitly")
                leaf.input_widths.append(w)
            for op in leaf.block.outputs:
                w = out_w[(leaf.index, op.index)]
                if w is None and self.lenient:
                    w = 0
                elif w is None:
                    raise ShapeMismatchError("cannot infer the width of an output port", block=leaf.path, port=op.name,
                                             hint="give the width explicitly")
                leaf.output_widths.append(w)
                if op.state_slice is not None:
                    _check_state_output(leaf, op, w)
            for wit in leaf.block.witnesses:
                width = wit.width
                leaf.witness_widths.append(
                    leaf.input_widths[leaf.block.input_names.index(width.input_name)] if isinstance(width, SameAs)
                    else width
                )
            if (leaf.block.witnesses or leaf.block.time_events) and isinstance(leaf.block.sample_time, Periodic):
                raise BlockDefinitionError(
                    "a periodic block cannot declare witnesses or time events", block=leaf.path,
                    hint="declare them on a continuous or inherited block; periodic blocks act at their hits",
                )
        self._src_of = src_of
        self._ext_w = ext_w

    def _describe_source(self, src: Union[LeafPort, str]) -> str:
        if isinstance(src, str):
            return f"exported input {src!r}"
        leaf = self.leaves[src[0]]
        return f"{leaf.path}.{leaf.block.outputs[src[1]].name}"

    # ------------------------------------------------------------ signals
    def _number_signals(self) -> None:
        self.signals: list[Signal] = []
        self.external_inputs: dict[str, ExternalInput] = {}
        for name, dsts in self._external_refs.items():
            sid = len(self.signals)
            w = self._ext_w[name]
            if w is None and self.lenient:
                w = 0
            elif w is None:
                raise ShapeMismatchError("cannot infer the width of an exported input", block=self.diagram.name, port=name)
            self.signals.append(Signal(sid, -1, -1, name, w))
            self.external_inputs[name] = ExternalInput(name, w, tuple(dsts), sid)
        for leaf in self.leaves:
            for op in leaf.block.outputs:
                sid = len(self.signals)
                self.signals.append(Signal(sid, leaf.index, op.index, f"{leaf.path}.{op.name}", leaf.output_widths[op.index]))
                leaf.output_signals.append(sid)
        for leaf in self.leaves:
            for p in leaf.block.inputs:
                src = self._src_of[(leaf.index, p.index)]
                if isinstance(src, str):
                    leaf.input_signals.append(self.external_inputs[src].signal)
                else:
                    leaf.input_signals.append(self.leaves[src[0]].output_signals[src[1]])

    # ------------------------------------------------------------ sorting
    def _sort(self) -> None:
        g = nx.DiGraph()
        for s in self.signals:
            g.add_node(s.id)
        for leaf in self.leaves:
            n_in = len(leaf.block.inputs)
            for p in leaf.block.outputs:
                for dep in p.depends_on:
                    if dep < n_in:  # delayed reads never feed through
                        g.add_edge(leaf.input_signals[dep], leaf.output_signals[p.index], via=(leaf.index, dep))
        try:
            cycle = nx.find_cycle(g)
        except nx.NetworkXNoCycle:
            cycle = None
        if cycle:
            steps = []
            for a, b in cycle:
                leaf_index, dep = g.edges[a, b]["via"]
                leaf = self.leaves[leaf_index]
                steps.append(
                    f"{self.signals[a].name} -> {leaf.path}.{leaf.block.inputs[dep].name} -> {self.signals[b].name}"
                )
            raise AlgebraicLoopError(
                "algebraic loop: these ports feed each other directly, with no state in between",
                cycle="\n    " + "\n    ".join(steps),
                hint="break the loop with a block that has no direct feedthrough (integrator, unit delay, ...)",
            )
        self.order: list[int] = list(nx.lexicographical_topological_sort(g))
        self.graph = g


def classify(block: Block) -> str:
    """'periodic', 'continuous', 'constant' or 'inherited' (for drawing and reports)."""
    st = block.sample_time if isinstance(block, LeafBlock) else Inherited()
    if isinstance(st, Periodic):
        return "periodic"
    if isinstance(st, Continuous):
        return "continuous"
    if isinstance(st, ConstantSampleTime):
        return "constant"
    return "inherited"


def _check_state_output(leaf: Leaf, port: Any, width: int) -> None:
    """An output read from the state: a periodic block's, inside its discrete state, of the port's width."""
    sl, size = port.state_slice, leaf.block.initial_discrete_state.size
    start, stop, _ = sl.indices(size)
    if not isinstance(leaf.block.sample_time, Periodic) or stop - start != width or sl.stop > size:
        raise BlockDefinitionError(
            "an output read from the state needs a periodic block and a slice of its discrete state",
            block=leaf.path, port=port.name,
            expected=f"{width} entr{'y' if width == 1 else 'ies'} of a discrete state of size {size} in a periodic block",
            found=f"state_slice {sl.start}:{sl.stop} in a block with sample time {leaf.block.sample_time!r}",
        )
