"""What a sweep computes: a *target* maps a group of cells to their metrics.

A target is a small picklable object sent with every Dask task. Cells
that share a :meth:`SweepTarget.structure_key` share one diagram: the worker
builds it once (:func:`cached_diagram`, one cache per worker process) and runs
the group's cells as contexts of that diagram, in one batch when the engine
supports it (:mod:`.batch`). Everything that differs between the cells of a
group goes through the :class:`~blockrc.framework.context.Context`.
"""

from __future__ import annotations

import hashlib
import json
import os
import socket
import time
import traceback
from abc import ABC, abstractmethod
from collections import OrderedDict
from typing import Any, Callable, Hashable, Sequence

from ..errors import BlockrcError
from ..framework.context import Context
from ..framework.diagram import Diagram
from ..simulation import SimulationOptions, SimulationResult
from .batch import simulate_contexts
from .cells import Cell, cell_key
from .store import CellOutcome

#: Diagrams kept per worker process (least recently used dropped first).
DIAGRAM_CACHE_SIZE = 32

_DIAGRAMS: "OrderedDict[tuple[str, Hashable], Any]" = OrderedDict()
_BUILDS = {"count": 0}


def cached_diagram(token: str, structure: Hashable, build: Callable[[], Any]) -> Any:
    """The object ``build()`` made for ``(token, structure)`` in this process, built once."""
    key = (token, structure)
    if key in _DIAGRAMS:
        _DIAGRAMS.move_to_end(key)
        return _DIAGRAMS[key]
    value = build()
    _BUILDS["count"] += 1
    _DIAGRAMS[key] = value
    while len(_DIAGRAMS) > DIAGRAM_CACHE_SIZE:
        _DIAGRAMS.popitem(last=False)
    return value


def diagram_builds() -> int:
    """How many diagrams this process has built through :func:`cached_diagram`."""
    return _BUILDS["count"]


def worker_name() -> str:
    """``host:pid`` of this process."""
    return f"{socket.gethostname()}:{os.getpid()}"


class SweepTarget(ABC):
    """Base class of sweep targets.

    Subclasses define how a group of cells that share a structure is prepared
    (:meth:`prepare`: build the diagram, once per worker), how one cell becomes a
    context (:meth:`context_for`), how long to simulate (:meth:`stop_time`) and
    what to measure (:meth:`measure`).
    """

    #: Simulation options of every run.
    options: SimulationOptions

    @abstractmethod
    def describe(self) -> dict[str, Any]:
        """A JSON-able description of what this target computes (stored with the results)."""

    @abstractmethod
    def structure_key(self, cell: Cell) -> Hashable:
        """The part of ``cell`` that changes the diagram (cells with equal keys share one)."""

    @abstractmethod
    def prepare(self, structure: Hashable) -> Any:
        """Build what the cells of ``structure`` share; must have a ``diagram`` attribute."""

    @abstractmethod
    def context_for(self, prepared: Any, cell: Cell) -> Context:
        """The context of one cell (parameters set on a fresh context of the diagram)."""

    @abstractmethod
    def stop_time(self, prepared: Any) -> float:
        """End time [s] of the runs of a group."""

    @abstractmethod
    def measure(self, prepared: Any, cell: Cell, result: SimulationResult) -> dict[str, Any]:
        """The metrics of one run (JSON-able values)."""

    def validate(self, cell: Cell) -> None:
        """Check a cell before it is sent to a worker (raise a BlockrcError if it is bad)."""

    @property
    def token(self) -> str:
        """A hash of :meth:`describe`: keys the per-worker diagram cache."""
        text = json.dumps(self.describe(), sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def run_group(self, structure: Hashable, cells: Sequence[Cell], use_batch: bool = True) -> list[CellOutcome]:
        """Run cells that share ``structure``; a failing cell becomes an outcome with ``error``.

        The cells run as one batch (:func:`~.batch.simulate_contexts`); if the batch
        fails, they run one by one so that only the failing cells are marked.
        """
        start = time.perf_counter()
        try:
            prepared = cached_diagram(self.token, structure, lambda: self.prepare(structure))
        except (Exception, SystemExit) as exc:  # noqa: BLE001 - the whole group fails with the build error
            message = _error_text(exc)
            share = (time.perf_counter() - start) / max(1, len(cells))
            return [CellOutcome(cell_key(c), dict(c), None, message, share, worker_name()) for c in cells]
        if len(cells) > 1 and use_batch:
            try:
                contexts = [self.context_for(prepared, c) for c in cells]
                results = simulate_contexts(prepared.diagram, self.stop_time(prepared), contexts, self.options)
                metrics = [self.measure(prepared, c, r) for c, r in zip(cells, results)]
            except (Exception, SystemExit):  # noqa: BLE001 - retried cell by cell below, which reports the error
                pass
            else:
                share = (time.perf_counter() - start) / len(cells)
                return [CellOutcome(cell_key(c), dict(c), m, None, share, worker_name()) for c, m in zip(cells, metrics)]
        return [self._run_one(prepared, c) for c in cells]

    def _run_one(self, prepared: Any, cell: Cell) -> CellOutcome:
        start = time.perf_counter()
        try:
            context = self.context_for(prepared, cell)
            (result,) = simulate_contexts(prepared.diagram, self.stop_time(prepared), [context], self.options)
            metrics = self.measure(prepared, cell, result)
        except (Exception, SystemExit) as exc:  # noqa: BLE001 - stored with the cell, the sweep goes on
            return CellOutcome(cell_key(cell), dict(cell), None, _error_text(exc),
                               time.perf_counter() - start, worker_name())
        return CellOutcome(cell_key(cell), dict(cell), metrics, None, time.perf_counter() - start, worker_name())


def _error_text(exc: BaseException) -> str:
    """``Type: message`` (with a BlockrcError's context lines) of a failed run."""
    if isinstance(exc, BlockrcError):
        return f"{type(exc).__name__}: {exc}"
    return "".join(traceback.format_exception_only(exc)).strip()


def run_group_task(target: SweepTarget, structure: Hashable, cells: Sequence[Cell], use_batch: bool = True) -> list[CellOutcome]:
    """The Dask task: :meth:`SweepTarget.run_group` (a module-level function, so it pickles by name)."""
    return target.run_group(structure, cells, use_batch)


class Prepared:
    """What a group of cells shares: the diagram, plus target-specific extras.

    Attributes
    ----------
    diagram : Diagram
        The built diagram.
    extras : dict
        Whatever the target needs to make contexts and measure (e.g. the case).
    """

    def __init__(self, diagram: Diagram, **extras: Any) -> None:
        self.diagram = diagram
        self.extras = extras

    def __getattr__(self, name: str) -> Any:
        try:
            return self.__dict__["extras"][name]
        except KeyError:
            raise AttributeError(name) from None
