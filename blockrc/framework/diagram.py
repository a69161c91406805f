"""Diagrams: blocks wired by port, nested as subsystems, immutable once built.

Use a :class:`DiagramBuilder` to add blocks, connect ports and export ports, then
``build()`` it into an immutable :class:`Diagram`. A diagram is itself a block: add
it to another builder to nest it; block paths are then ``outer/inner/leaf``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable, Optional, Union

from ..errors import (
    DiagramError,
    DuplicateNameError,
    FanInError,
    UnconnectedInputError,
    UnknownPortError,
)
from .block import Block, LeafBlock, check_name
from .ports import PortRef

if TYPE_CHECKING:
    from .flat import FlatSystem

PortLike = Union[PortRef, str]


@dataclass(frozen=True)
class Connection:
    """A wire from an output port to an input port of blocks in one diagram."""

    source: PortRef
    destination: PortRef

    def __str__(self) -> str:
        return f"{self.source} -> {self.destination}"


class Diagram(Block):
    """An immutable, validated diagram; usable as a block in another diagram.

    Do not construct directly: use :class:`DiagramBuilder`.
    """

    def __init__(
        self,
        name: str,
        blocks: tuple[Block, ...],
        connections: tuple[Connection, ...],
        exported_inputs: dict[str, tuple[PortRef, ...]],
        exported_outputs: dict[str, PortRef],
    ) -> None:
        self.name = name
        self._blocks = blocks
        self._by_name = {b.name: b for b in blocks}
        self._connections = connections
        self._exported_inputs = dict(exported_inputs)
        self._exported_outputs = dict(exported_outputs)
        self._flat: Optional["FlatSystem"] = None
        self._derived: dict[Any, Any] = {}
        self._frozen = True

    def __setattr__(self, key: str, value: Any) -> None:
        if getattr(self, "_frozen", False) and key != "_flat":
            raise AttributeError(f"diagram {self.name!r} is immutable; build a new one")
        object.__setattr__(self, key, value)

    def __getstate__(self) -> dict[str, Any]:
        # what was derived (compiled functions and the like) is made again where it is used
        return {**self.__dict__, "_derived": {}}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)

    def derived(self, key: Any, make: Callable[[], Any]) -> Any:
        """A value derived from this diagram (e.g. the simulator's numeric functions):
        ``make()`` the first time ``key`` is asked for, then the same object. It is
        kept as long as the diagram and is not part of a copy or pickle."""
        store = self._derived
        if key not in store:
            store[key] = make()
        return store[key]

    @property
    def blocks(self) -> tuple[Block, ...]:
        """The direct children, in the order they were added."""
        return self._blocks

    @property
    def connections(self) -> tuple[Connection, ...]:
        return self._connections

    @property
    def exported_inputs(self) -> dict[str, tuple[PortRef, ...]]:
        return dict(self._exported_inputs)

    @property
    def exported_outputs(self) -> dict[str, PortRef]:
        return dict(self._exported_outputs)

    @property
    def input_names(self) -> tuple[str, ...]:
        return tuple(self._exported_inputs)

    @property
    def output_names(self) -> tuple[str, ...]:
        return tuple(self._exported_outputs)

    def block(self, path: str) -> Block:
        """The block at ``path`` (``"a/b/c"``) below this diagram."""
        node: Block = self
        for part in path.split("/"):
            if not isinstance(node, Diagram) or part not in node._by_name:
                raise DiagramError("no block at this path", block=f"{self.name}/{path}", found=part)
            node = node._by_name[part]
        return node

    @property
    def flat(self) -> "FlatSystem":
        """The flattened view (leaves with full paths, sorted), built once."""
        if self._flat is None:
            from .flat import FlatSystem

            self._flat = FlatSystem(self)
        return self._flat

    def create_context(self) -> Any:
        """A fresh :class:`~blockrc.framework.context.Context` with default values."""
        from .context import Context

        return Context(self)

    def __repr__(self) -> str:
        return f"Diagram({self.name!r}, {len(self._blocks)} blocks)"


class DiagramBuilder:
    """Collects blocks and wires, then builds an immutable :class:`Diagram`.

    Parameters
    ----------
    name : str
        The diagram's name (the first part of every block path under it).
    derived_from : Diagram, optional
        A built diagram whose (immutable) leaf blocks this builder may reuse, for
        transforms that rebuild a diagram with a change (a loop opening). Any other
        leaf block belongs to the one builder it was first added to.

    Examples
    --------
    >>> from blockrc import DiagramBuilder, Constant, Gain
    >>> b = DiagramBuilder("demo")
    >>> c = b.add(Constant("c", 2.0))
    >>> g = b.add(Gain("g", 3.0))
    >>> b.connect(c.output("y"), g.input("u"))
    >>> b.export_output(g.output("y"), "y")
    >>> d = b.build()
    >>> d.output_names
    ('y',)
    """

    def __init__(self, name: str, *, derived_from: Optional[Diagram] = None) -> None:
        self.name = check_name(name, "diagram")
        # a transform of a built diagram (e.g. a loop opening) may reuse its immutable leaf blocks
        self._derived_from = {id(leaf.block) for leaf in derived_from.flat.leaves} if derived_from is not None else set()
        self._blocks: dict[str, Block] = {}
        self._connections: list[Connection] = []
        self._source_of: dict[PortRef, Connection] = {}  # destination -> its connection
        self._exported_destinations: set[PortRef] = set()
        self._exported_inputs: dict[str, list[PortRef]] = {}
        self._exported_outputs: dict[str, PortRef] = {}
        self._built = False

    def add(self, block: Block) -> Any:
        """Add a leaf block or a built diagram; returns it, for wiring."""
        self._check_open()
        if not isinstance(block, (LeafBlock, Diagram)):
            raise DiagramError(
                "only blocks and built diagrams can be added",
                block=self.name,
                expected="LeafBlock or Diagram (call build() on a DiagramBuilder)",
                found=type(block).__name__,
            )
        if block.name in self._blocks:
            raise DuplicateNameError(
                "two blocks with the same name", block=f"{self.name}/{block.name}", hint="give each block a unique name"
            )
        if isinstance(block, LeafBlock) and id(block) not in self._derived_from:
            block._take(self.name, self)
        self._blocks[block.name] = block
        return block

    def connect(self, source: PortLike, destination: PortLike) -> None:
        """Wire output ``source`` to input ``destination`` (``"block.port"`` strings work)."""
        self._check_open()
        src = self._resolve(source, "out")
        dst = self._resolve(destination, "in")
        c = self._source_of.get(dst)
        if c is not None:
            raise FanInError(
                "input port already has a source (fan-in is not allowed; use a Sum block)",
                block=f"{self.name}/{dst.block.name}",
                port=dst.name,
                expected="one source",
                found=f"{c.source} and {src}",
            )
        if dst in self._exported_destinations:
            raise FanInError(
                "input port is already fed by an exported input",
                block=f"{self.name}/{dst.block.name}",
                port=dst.name,
            )
        self._connections.append(Connection(src, dst))
        self._source_of[dst] = self._connections[-1]

    def export_input(self, destination: PortLike, name: Optional[str] = None) -> str:
        """Make an inner input port an input of the diagram (several may share a name)."""
        self._check_open()
        dst = self._resolve(destination, "in")
        name = check_name(name or dst.name, "port")
        if dst in self._source_of or dst in self._exported_destinations:
            raise FanInError("input port already has a source", block=f"{self.name}/{dst.block.name}", port=dst.name)
        self._exported_inputs.setdefault(name, []).append(dst)
        self._exported_destinations.add(dst)
        return name

    def export_output(self, source: PortLike, name: Optional[str] = None) -> str:
        """Make an inner output port an output of the diagram."""
        self._check_open()
        src = self._resolve(source, "out")
        name = check_name(name or src.name, "port")
        if name in self._exported_outputs:
            raise DuplicateNameError("two exported outputs with the same name", block=self.name, port=name)
        self._exported_outputs[name] = src
        return name

    def build(self) -> Diagram:
        """Validate and return the immutable diagram.

        Raises
        ------
        UnconnectedInputError, AlgebraicLoopError, ShapeMismatchError, ...
            With the block path and port.
        """
        self._check_open()
        fed = {c.destination for c in self._connections}
        for refs in self._exported_inputs.values():
            fed.update(refs)
        for block in self._blocks.values():
            for port in block.input_names:
                if PortRef(block, "in", port) not in fed:
                    raise UnconnectedInputError(
                        "input port is not connected",
                        block=f"{self.name}/{block.name}",
                        port=port,
                        hint="connect it, or export it with export_input()",
                    )
        diagram = Diagram(
            self.name,
            tuple(self._blocks.values()),
            tuple(self._connections),
            {k: tuple(v) for k, v in self._exported_inputs.items()},
            dict(self._exported_outputs),
        )
        from .flat import FlatSystem

        # Validate widths, feedthrough and loops now. A diagram with exported inputs
        # may leave widths open until it is embedded (its parent checks again).
        FlatSystem(diagram, lenient=bool(self._exported_inputs))
        for block in self._blocks.values():
            if isinstance(block, LeafBlock):
                block._freeze()
        self._built = True
        return diagram

    # ----------------------------------------------------------- helpers
    def _check_open(self) -> None:
        if self._built:
            raise DiagramError("builder was already built; start a new DiagramBuilder", block=self.name)

    def _resolve(self, ref: PortLike, kind: str) -> PortRef:
        if isinstance(ref, str):
            block_name, sep, port = ref.partition(".")
            if not sep:
                raise DiagramError("port reference must read 'block.port'", block=self.name, found=repr(ref))
            if block_name not in self._blocks:
                raise UnknownPortError(
                    "no block of this name in the diagram",
                    block=f"{self.name}/{block_name}",
                    expected=f"one of {list(self._blocks)}",
                )
            block = self._blocks[block_name]
            return block.input(port) if kind == "in" else block.output(port)
        if not isinstance(ref, PortRef):
            raise DiagramError("expected a port reference", block=self.name, found=repr(ref))
        if ref.kind != kind:
            wanted = "an output (source)" if kind == "out" else "an input (destination)"
            raise DiagramError(
                "wrong port direction", block=f"{self.name}/{ref.block.name}", port=ref.name, expected=wanted
            )
        if self._blocks.get(ref.block.name) is not ref.block:
            raise DiagramError(
                "block is not part of this diagram; add() it first", block=f"{self.name}/{ref.block.name}"
            )
        return ref
