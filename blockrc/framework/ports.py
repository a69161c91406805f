"""Port declarations and port references.

A leaf block declares :class:`InputPort` and :class:`OutputPort` objects in its
constructor. Wiring uses :class:`PortRef`, obtained from ``block.input(name)`` or
``block.output(name)`` (also on a diagram used as a subsystem).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable, Optional, Union

if TYPE_CHECKING:
    from .block import Block


@dataclass(frozen=True)
class SameAs:
    """Width marker: this port's width equals that of input port ``input_name``."""

    input_name: str


Width = Union[int, None, SameAs]


@dataclass(frozen=True)
class PerSecond:
    """Unit marker: this port's unit is that of input ``input_name`` per second (``rad`` -> ``rad/s``)."""

    input_name: str


@dataclass(frozen=True)
class AnyInput:
    """Unit marker: the unit shared by the block's inputs that have one (a Sum of angles is an angle)."""


#: A port's unit: a name (``"rad"``, ``"N.m"``, FMI spelling), ``None`` (not declared), or
#: :class:`SameAs` / :class:`PerSecond` / :class:`AnyInput` (derived from the inputs,
#: resolved per diagram by :mod:`blockrc.framework.units`).
Unit = Union[str, None, SameAs, PerSecond, AnyInput]


@dataclass(frozen=True)
class InputPort:
    """A declared input port.

    ``width`` is an int, or ``None`` for "whatever its source provides";
    ``unit`` the unit the block expects (documentation, plots), or ``None``.
    """

    name: str
    index: int
    width: Optional[int]
    unit: Optional[str] = None


@dataclass(frozen=True)
class OutputPort:
    """A declared output port.

    Attributes
    ----------
    name, index : str, int
        Port name and position among the block's outputs.
    width : int or SameAs
        Signal width, possibly that of an input.
    callback : callable
        ``callback(t, x, u, p) -> value``, pure.
    depends_on : tuple of int
        Indices (into the block's inputs, delayed inputs numbered after the regular
        ones) of the inputs this output depends on directly (feedthrough).
    unit : str, SameAs, PerSecond, AnyInput or None
        The output's unit, or how it follows from the inputs' (see :data:`Unit`).
    state_slice : slice or None
        For a periodic block: the entries of its discrete state that the output
        equals once the block has had its first sample hit (the callback must
        give the same values). A fused sample hit then reads them from the state
        instead of calling the callback.
    """

    name: str
    index: int
    width: Union[int, SameAs]
    callback: Callable[..., Any]
    depends_on: tuple[int, ...]
    unit: Unit = None
    state_slice: Optional[slice] = None


@dataclass(frozen=True)
class DelayedInput:
    """A declared read of an input port's past value ``u(t - delay_s)``.

    The delayed value is passed to the block's callbacks after the regular inputs.
    ``initial_history(t)`` gives the input for ``t`` before the start of a run
    (default: zero); ``history_breakpoints`` lists its non-smooth instants.
    """

    port_index: int
    delay_s: float
    initial_history: Optional[Callable[[float], Any]]
    history_breakpoints: tuple[float, ...]


@dataclass(frozen=True)
class PortRef:
    """A reference to a port of a block (leaf or diagram) for wiring.

    Attributes
    ----------
    block : Block
        The block that owns the port.
    kind : {"in", "out"}
        Input or output.
    name : str
        Port name.
    """

    block: "Block"
    kind: str
    name: str

    def __str__(self) -> str:
        return f"{self.block.name}.{self.name}"
