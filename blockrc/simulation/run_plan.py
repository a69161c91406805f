"""The plan of a whole run: every event, interval and delay-history read, in order.

The scheduler's timing never depends on values, so running it once with the
values left out (:class:`~blockrc.simulation.unrolled._Tracer`) yields the
complete plan of a run. The plan is a list of *units*. A unit is one pass of the
scheduler's loop: the sample instant at its start, if one is due (the fused
event of the rates that hit), then the integration interval up to the next
break, or, at the stop time, the final record.

Delay histories are numbered pieces, one per interval and delayed input (slot);
the pieces before the start (from the initial history) come first. A unit reads
pieces by their number; relative to the pieces that exist when the unit starts,
a read is "the r-th newest piece of slot s". Units that are alike -- same kind,
same length, same relative reads at the same relative times -- compute the same
function of their inputs: :meth:`Unit.signature` says when, and the run function
evaluates such a stretch of units as one ``mapaccum`` call
(:mod:`~blockrc.simulation.run_builder`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Hashable, Optional

import numpy as np

#: Times in a signature are rounded to this many decimals of a second [s].
SIGNATURE_DECIMALS = 11


@dataclass(frozen=True)
class PieceRef:
    """Piece ``index`` of delay slot ``slot`` (the object stored in the tracer's history tracks)."""

    slot: int
    index: int


@dataclass(frozen=True)
class Read:
    """A read of delay slot ``slot``: piece ``piece``, which spans ``[a, b]`` [s]."""

    slot: int
    piece: int
    a: float
    b: float


@dataclass
class Unit:
    """One pass of the scheduler's loop (see the module docstring).

    Attributes
    ----------
    start : float
        Time of the unit's start [s] (its event instant, or its interval's start).
    pieces : tuple of int
        Pieces of each slot that exist when the unit starts.
    hitting : frozenset of int, optional
        The rates that hit at ``start``; None without an event.
    event_reads : tuple of Read
        The history the event reads (one per slot).
    end : float, optional
        End of the unit's interval [s]; None for the final record.
    interval_reads : tuple of Read
        The history the interval reads (one per slot).
    final : bool
        The unit records the values just after the event at the stop time.
    """

    start: float
    pieces: tuple[int, ...]
    hitting: Optional[frozenset[int]] = None
    event_reads: tuple[Read, ...] = ()
    end: Optional[float] = None
    interval_reads: tuple[Read, ...] = ()
    final: bool = False

    def age(self, read: Read) -> int:
        """``r`` of the read: 1 for the newest piece of its slot when the unit starts."""
        return self.pieces[read.slot] - read.piece

    def signature(self) -> Hashable:
        """Equal for units that compute the same function of their inputs."""

        def rel(t: float) -> float:
            return round(t - self.start, SIGNATURE_DECIMALS)

        def reads(rs: tuple[Read, ...]) -> tuple[Any, ...]:
            return tuple((r.slot, self.age(r), rel(r.a), rel(r.b)) for r in rs)

        hitting = None if self.hitting is None else tuple(sorted(self.hitting))
        length = None if self.end is None else rel(self.end)
        return (hitting, reads(self.event_reads), length, reads(self.interval_reads), self.final)

    def times(self, unit_nodes: np.ndarray) -> np.ndarray:
        """The unit's recorded instants: the interval's nodes, or the final instant."""
        if self.end is None:
            return np.array([self.start])
        times = self.start + (self.end - self.start) * unit_nodes
        times[-1] = self.end
        return times


@dataclass
class RunPlan:
    """The plan of one run from ``start`` to ``stop``.

    Attributes
    ----------
    units : list of Unit
        In order.
    initial_pieces : list of list of ndarray
        Per slot, the Chebyshev coefficients (nodes x width) of the pieces made
        from the initial history, numbered from 0.
    events : list of float
        The sample instants.
    """

    start: float
    stop: float
    units: list[Unit] = field(default_factory=list)
    initial_pieces: list[list[np.ndarray]] = field(default_factory=list)
    initial_bounds: list[list[tuple[float, float]]] = field(default_factory=list)
    events: list[float] = field(default_factory=list)

    def depths(self) -> list[int]:
        """Per slot, the oldest piece any unit reads (the history a run carries), at least 1."""
        depth = [1] * len(self.initial_pieces)
        for unit in self.units:
            for read in unit.event_reads + unit.interval_reads:
                depth[read.slot] = max(depth[read.slot], unit.age(read))
        return depth

    def stretches(self) -> list[list[Unit]]:
        """The units cut into maximal stretches of equal signature."""
        out: list[list[Unit]] = []
        last: Any = object()
        for unit in self.units:
            sig = unit.signature()
            if out and sig == last:
                out[-1].append(unit)
            else:
                out.append([unit])
                last = sig
        return out

    def describe(self) -> list[Any]:
        """Everything the plan fixes, as plain values (hashed into the run's cache key)."""
        units = [
            (u.start, u.pieces, None if u.hitting is None else sorted(u.hitting),
             [(r.slot, r.piece, r.a, r.b) for r in u.event_reads], u.end,
             [(r.slot, r.piece, r.a, r.b) for r in u.interval_reads], u.final)
            for u in self.units
        ]
        return [self.start, self.stop, units, self.events, self.initial_bounds]
