"""Declared events of a leaf block: witness functions, time events, run resources.

A block declares these in its constructor, like its ports:

* a :class:`Witness` -- a guard function ``g(t, x, u, p)`` whose zero crossings
  (in a :class:`Direction`) are located by the scheduler, with what happens at
  the crossing: a ``reset`` of the block's continuous state and/or an ``update``
  of its discrete state (a *state event*);
* a :class:`TimeEvent` -- a callback ``next_time(t, x, p)`` announcing the next
  instant at which the block's ``reset``/``update`` apply; the scheduler lands on
  it exactly (a *time event*);
* a :class:`RunResource` -- something opened once per run (an FMU instance, a
  file) and closed when the run ends, fails or is interrupted. Its handle reaches
  the block's callbacks as ``x.resource``.

What the scheduler does with them is written down in ``docs/semantics.md``
(rules E1-E9).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from typing import Any, Callable, Optional, Union

from .ports import SameAs


class Direction(str, Enum):
    """Which zero crossings of a witness count.

    ``RISING``: from negative to zero or positive; ``FALLING``: from positive to
    zero or negative; ``BOTH``: either.
    """

    RISING = "rising"
    FALLING = "falling"
    BOTH = "both"

    @property
    def allows_rising(self) -> bool:
        return self is not Direction.FALLING

    @property
    def allows_falling(self) -> bool:
        return self is not Direction.RISING


@dataclass(frozen=True)
class Witness:
    """A declared zero-crossing function of a block.

    Attributes
    ----------
    name : str
        Name, unique within the block (used in ``result.events``).
    guard : callable
        ``g(t, x, u, p)``: a scalar or a vector of ``width`` values; each element is
        watched on its own.
    direction : Direction
        Which crossings fire.
    width : int or SameAs
        Number of elements of ``g``.
    reset : callable or None
        ``reset(t, x, u, p)`` -> the block's new continuous state.
    update : callable or None
        ``update(t, x, u, p)`` -> the block's new discrete state.
    """

    name: str
    guard: Callable[..., Any]
    direction: Direction
    width: Union[int, SameAs]
    reset: Optional[Callable[..., Any]]
    update: Optional[Callable[..., Any]]


@dataclass(frozen=True)
class TimeEvent:
    """A declared time event of a block.

    Attributes
    ----------
    name : str
        Name, unique within the block.
    next_time : callable
        ``next_time(t, x, p)`` -> the next event instant [s] (``inf``: none). Called
        at the start of a run and after every event instant.
    reset, update : callable or None
        As for :class:`Witness`.
    """

    name: str
    next_time: Callable[..., Any]
    reset: Optional[Callable[..., Any]]
    update: Optional[Callable[..., Any]]


@dataclass(frozen=True)
class RunResource:
    """Something a block needs once per run.

    Attributes
    ----------
    open : callable
        ``open(start_time_s, p)`` -> a handle, called when a run starts, with the
        run's parameters of the block.
    close : callable or None
        ``close(handle)``, called exactly once when the run ends, fails or is
        interrupted (``Simulator.close()``).
    """

    open: Callable[[float, dict[str, Any]], Any]
    close: Optional[Callable[[Any], None]]


__all__ = ["Direction", "Witness", "TimeEvent", "RunResource"]
