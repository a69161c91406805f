"""How a run starts: one source for the simulator, the whole-run tracer and the FMU exporter.

* :func:`max_interval_s` -- the longest integration interval (the option, else the
  shortest transport delay, at most 1 s);
* :func:`default_values` -- the blocks' default continuous and discrete states and
  parameters, flat in :class:`~blockrc.framework.layout.Layout` order;
* :func:`held_before_first_hit` -- the outputs of periodic blocks before their
  first hit, ``g(t0, x0, 0)`` with the inputs taken as zero (rule S4 of
  ``docs/semantics.md``), numerically (:func:`held_vector`) or on CasADi symbols;
* :func:`initial_history` -- the past of every delayed read before the start, cut
  into pieces at its breakpoints and at most ``max_interval`` long, and the
  breakpoints those pieces put in the run (``b + delay``).

The exporter emits what these give into the generated C, so an exported FMU
starts exactly like a native run.
"""

from __future__ import annotations

import bisect
from typing import Any, Callable, Optional, Sequence

import numpy as np

from ..framework.flat import FlatSystem
from ..framework.layout import Layout
from .history import HistoryTrack
from .options import SimulationOptions

#: Longest integration interval when no delay is shorter and the option is not set [s].
DEFAULT_MAX_INTERVAL_S = 1.0
#: Instants closer than this (relative to ``max(1, |t|)``) are one instant: the
#: scheduler's bound for breakpoints, interval ends and the longest interval.
INSTANT_TOLERANCE = 1e-12


def max_interval_s(layout: Layout, options: SimulationOptions) -> float:
    """The longest integration interval [s]: ``options.max_interval_s``, else the
    shortest transport delay (its history pieces are then one interval each), at
    most :data:`DEFAULT_MAX_INTERVAL_S`."""
    delays = [slot.spec.delay_s for slot in layout.delays]
    return options.max_interval_s or min(delays + [DEFAULT_MAX_INTERVAL_S])


def default_values(flat: FlatSystem, layout: Layout) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(xc, xd, p)``: the blocks' default states and parameters, flat."""
    leaves = flat.leaves
    xc = np.concatenate([leaf.block.initial_continuous_state.reshape(-1) for leaf in leaves] + [np.zeros(0)])
    xd = np.concatenate([leaf.block.initial_discrete_state.reshape(-1) for leaf in leaves] + [np.zeros(0)])
    p = np.concatenate([layout.pack_params(leaf.index, leaf.block.parameters) for leaf in leaves] + [np.zeros(0)])
    return xc.astype(float), xd.astype(float), p.astype(float)


def held_before_first_hit(layout: Layout, output: Callable[[Any, int, list[Any]], Any], zeros: Callable[[int], Any]) -> list[Any]:
    """Held outputs of every periodic block before its first hit (rule S4), in
    ``layout.held_signals`` order: each output at the start time from the block's
    initial discrete state, with every input (regular and delayed) zero.

    ``output(leaf, j, u)`` evaluates output ``j`` of ``leaf`` with inputs ``u``
    (numerically, or on CasADi symbols for the whole-run tracer); ``zeros(n)``
    makes a zero input of width ``n`` of the same kind.
    """
    values: dict[int, Any] = {}
    for leaf in layout.flat.leaves:
        if not leaf.is_periodic:
            continue
        u = [zeros(w) for w in leaf.input_widths] + [zeros(leaf.input_widths[d.port_index]) for d in leaf.block.delayed_inputs]
        for j, sid in enumerate(leaf.output_signals):
            values[sid] = output(leaf, j, u)
    return [values[sid] for sid in layout.held_signals]


def held_vector(
    numeric: Any, layout: Layout, t: float, xd: np.ndarray, p: np.ndarray, resources: Optional[Sequence[Any]] = None,
) -> np.ndarray:
    """:func:`held_before_first_hit` as numbers: the ``held`` vector of a run
    starting at ``t`` (``numeric``: the diagram's NumericSystem; ``resources``: the
    run resource of each leaf, or None)."""
    def output(leaf: Any, j: int, u: list[Any]) -> np.ndarray:
        li = leaf.index
        return numeric.leaves[li].output(j, t, np.zeros(0), xd[layout.xd[li]], u, p[layout.params[li]],
                                         resources[li] if resources else None)

    parts = held_before_first_hit(layout, output, np.zeros)
    return np.concatenate(parts) if parts else np.zeros(0)


def initial_history(layout: Layout, t0: float, max_interval: float) -> tuple[list[HistoryTrack], list[float]]:
    """The history of every delayed read on ``[t0 - delay, t0]``, and the run's
    breakpoints it implies (sorted).

    Each history is cut at its declared breakpoints and into pieces at most
    ``max_interval`` long, sampled from the block's initial history function; the
    end ``b`` of each piece makes ``b + delay`` a breakpoint of the run.
    """
    tracks = [HistoryTrack(slot.width, layout.nodes, slot.spec.initial_history) for slot in layout.delays]
    breaks: list[float] = []
    for slot, track in zip(layout.delays, tracks):
        tau = slot.spec.delay_s
        a0 = t0 - tau
        cuts = sorted({a0, t0, *[b for b in slot.spec.history_breakpoints if a0 < b < t0]})
        edges = [cuts[0]]
        for b in cuts[1:]:
            n = max(1, int(np.ceil((b - edges[-1]) / max_interval - 1e-9)))
            start = edges[-1]
            edges += [start + (b - start) * (k + 1) / n for k in range(n)]
        for a, b in zip(edges[:-1], edges[1:]):
            track.add_initial(a, b)
            bisect.insort(breaks, b + tau)
    return tracks, breaks


__all__ = [
    "DEFAULT_MAX_INTERVAL_S", "INSTANT_TOLERANCE", "max_interval_s", "default_values", "held_before_first_hit", "held_vector", "initial_history",
]
