"""Open a closed loop at an input port, for its loop transfer function.

A closed loop without exported inputs has no transfer function to plot.
:func:`open_loop_at` rebuilds the diagram with the wire into one input port cut:
the port is fed by the new exported input :data:`LOOP_INPUT`, and the signal that
fed it becomes the exported output :data:`LOOP_RETURN`. Linearised
(:func:`blockrc.analysis.linearize`), ``G = sys[LOOP_RETURN, LOOP_INPUT]`` is the
response once around the loop, and the loop transfer function in the negative
feedback convention (closed loop ``1 + L``, critical point ``-1``) is ``L = -G``.
Only the subsystems on the path to the port are rebuilt; every other block is
reused as it is (blocks and built diagrams are immutable).
"""

from __future__ import annotations

from typing import Any

from ..errors import DiagramError
from ..framework.block import LeafBlock
from ..framework.diagram import Diagram, DiagramBuilder
from ..framework.ports import PortRef

#: Name of the exported input that feeds the cut port.
LOOP_INPUT = "loop_input"
#: Name of the exported output that carries the signal which fed the cut port.
LOOP_RETURN = "loop_return"
#: Name of the pass-through block inserted at the cut.
OPENING_BLOCK = "loop_opening"


class LoopOpening(LeafBlock):
    """Pass-through of a known width at a loop opening: ``y = u`` (inherited timing).

    Ports
    -----
    u : input, width n
    y : output, width n (direct feedthrough)
    """

    def __init__(self, name: str, width: int) -> None:
        super().__init__(name)
        self.declare_input("u", width)
        self.declare_output("y", lambda t, x, u, p: u[0], width=width)


def open_loop_at(diagram: Diagram, port: str) -> Diagram:
    """The diagram with the wire into input ``port`` cut (see the module docstring).

    Parameters
    ----------
    diagram : Diagram
        A built diagram.
    port : str
        ``"path/to/block.port"``: an input port of a leaf block or of a subsystem,
        below ``diagram`` (its own name may be left out of the path). The wire into
        it must be drawn in the block's parent (not an exported input of the parent).

    Returns
    -------
    Diagram
        The same diagram with the exported input ``loop_input`` and the exported
        output ``loop_return``.

    Raises
    ------
    DiagramError
        If the port does not exist, is fed through an exported input, or the
        names ``loop_input`` / ``loop_return`` are taken.
    """
    block_path, sep, port_name = port.rpartition(".")
    if not sep or not block_path:
        raise DiagramError("a loop opening is an input port 'path/block.port'", block=diagram.name, found=repr(port))
    parts = block_path.split("/")
    if parts[0] == diagram.name and len(parts) > 1 and not _has_child(diagram, parts[0]):
        parts = parts[1:]
    for name in (LOOP_INPUT, LOOP_RETURN):
        if name in diagram.input_names or name in diagram.output_names:
            raise DiagramError("the diagram already has a port named like the loop opening's", block=diagram.name,
                               port=name)
    return _rebuild(diagram, diagram.name, parts, port_name, port, diagram)


def _has_child(diagram: Diagram, name: str) -> bool:
    return any(b.name == name for b in diagram.blocks)


def _rebuild(diagram: Diagram, path: str, parts: list[str], port_name: str, spec: str, top: Diagram) -> Diagram:
    child_name = parts[0]
    if not _has_child(diagram, child_name):
        raise DiagramError("no block at the loop opening's path", block=f"{path}/{child_name}", found=spec,
                           expected=f"one of {[b.name for b in diagram.blocks]}")
    b = DiagramBuilder(diagram.name, derived_from=top)
    replaced: dict[int, Any] = {}
    for block in diagram.blocks:
        if block.name == child_name and len(parts) > 1:
            if not isinstance(block, Diagram):
                raise DiagramError("the loop opening's path goes through a leaf block", block=f"{path}/{block.name}",
                                   found=spec)
            new = _rebuild(block, f"{path}/{block.name}", parts[1:], port_name, spec, top)
            replaced[id(block)] = new
            b.add(new)
        else:
            b.add(block)

    def ref(r: PortRef) -> PortRef:
        block = replaced.get(id(r.block), r.block)
        return block.input(r.name) if r.kind == "in" else block.output(r.name)

    cut_source = None
    for c in diagram.connections:
        if len(parts) == 1 and c.destination.block.name == child_name and c.destination.name == port_name:
            cut_source = c.source
            continue
        b.connect(ref(c.source), ref(c.destination))
    for name, refs in diagram.exported_inputs.items():
        for r in refs:
            b.export_input(ref(r), name)
    for name, r in diagram.exported_outputs.items():
        b.export_output(ref(r), name)
    if len(parts) > 1:
        child = replaced[id(next(blk for blk in diagram.blocks if blk.name == child_name))]
        b.export_input(child.input(LOOP_INPUT), LOOP_INPUT)
        b.export_output(child.output(LOOP_RETURN), LOOP_RETURN)
        return b.build()
    target = next(blk for blk in diagram.blocks if blk.name == child_name)
    if port_name not in target.input_names:
        raise DiagramError("no such input port at the loop opening", block=f"{path}/{child_name}", port=port_name,
                           expected=f"one of {list(target.input_names)}")
    if cut_source is None:
        raise DiagramError(
            "the loop opening's port is fed through an exported input of its subsystem", block=f"{path}/{child_name}",
            port=port_name, hint="open the loop one level up, at the subsystem's input port",
        )
    if _has_child(diagram, OPENING_BLOCK):
        raise DiagramError("a block is already named like the loop opening", block=f"{path}/{OPENING_BLOCK}")
    opening = b.add(LoopOpening(OPENING_BLOCK, _source_width(top, path, cut_source)))
    b.export_input(opening.input("u"), LOOP_INPUT)
    b.connect(opening.output("y"), target.input(port_name))
    b.export_output(ref(cut_source), LOOP_RETURN)
    return b.build()


def _source_width(top: Diagram, path: str, source: PortRef) -> int:
    """Width of the signal at ``source``, from the flattened top diagram (where every width is known)."""
    block, name = source.block, source.name
    while isinstance(block, Diagram):
        inner = block.exported_outputs[name]
        block, name = inner.block, inner.name
    for leaf in top.flat.leaves:
        if leaf.block is block:
            return leaf.output_widths[block.output_names.index(name)]
    raise DiagramError("cannot find the width of the signal at the loop opening", block=path, port=str(source))
