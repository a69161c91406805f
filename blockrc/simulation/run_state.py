"""The state of one run: everything the scheduler advances, in one object.

A :class:`RunState` holds the time and the next sample tick, the continuous and
discrete states, the held outputs of periodic blocks, the parameters and fixed
inputs, the delay histories and their pending breakpoints, and the event
bookkeeping (last sign of every witness element, announced time events, a
crossing waiting to be applied, the recent state-event instants). It is owned by
one :class:`~blockrc.simulation.simulator.Simulator`; ``sim.state`` exposes it and
``sim.context`` snapshots it into a :class:`~blockrc.framework.context.Context`
from which a new run continues exactly where this one stands.

Run resources (FMU instances, ...) are not part of a snapshot: they belong to the
run that opened them.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any, Optional

import numpy as np

from .history import HistoryTrack


@dataclass
class RunState:
    """One run's values (see the module docstring).

    Attributes
    ----------
    t : float
        Current time [s].
    next_tick : int or None
        The next sample tick still to be processed (None: no periodic block).
    xc, xd, held, p, ext : ndarray
        Continuous state, discrete state, held outputs, parameters, fixed inputs
        (flat, in :class:`~blockrc.framework.layout.Layout` order).
    tracks : list of HistoryTrack
        The recorded past of every delayed read.
    breaks : list of float
        Sorted instants where an integration interval must end (delay breakpoints).
    final_point : bool
        Whether the last recorded sample is a run's final value (replaced when the
        run continues).
    signs : ndarray
        Last nonzero sign of every witness element (0: not known yet).
    next_times : ndarray
        The instant each time event announced.
    pending : ndarray or None
        Witness elements whose crossing was located at ``t`` and is still to be applied.
    events_done : bool
        Whether the events at ``t`` were processed.
    started : bool
        Whether the run's first instant was processed.
    short_gaps : int
        Number of consecutive state-event instants closer than the Zeno gap.
    last_state_event : float
        Time of the last state-event instant (``-inf``: none).
    hit_rates : frozenset of int
        The rates that had a sample hit in this run (a copy starts with none: the
        blocks of a continued run meet their run resources first).
    """

    t: float
    next_tick: Optional[int]
    xc: np.ndarray
    xd: np.ndarray
    held: np.ndarray
    p: np.ndarray
    ext: np.ndarray
    tracks: list[HistoryTrack]
    breaks: list[float]
    signs: np.ndarray
    next_times: np.ndarray
    final_point: bool = False
    pending: Optional[np.ndarray] = None
    events_done: bool = False
    started: bool = False
    short_gaps: int = 0
    last_state_event: float = float("-inf")
    resources: list[Any] = field(default_factory=list)
    hit_rates: frozenset[int] = frozenset()

    def copy(self) -> "RunState":
        """An independent copy (arrays and histories copied; no run resources)."""
        return replace(
            self,
            xc=np.array(self.xc, dtype=float), xd=np.array(self.xd, dtype=float),
            held=np.array(self.held, dtype=float), p=np.array(self.p, dtype=float),
            ext=np.array(self.ext, dtype=float),
            tracks=[HistoryTrack(tr.width, tr.nodes, tr.initial, list(tr.starts), list(tr.pieces)) for tr in self.tracks],
            breaks=list(self.breaks), signs=self.signs.copy(), next_times=self.next_times.copy(),
            pending=None if self.pending is None else self.pending.copy(), resources=[],
            hit_rates=frozenset(),
        )


__all__ = ["RunState"]
