"""The FMU instances of one block in one run: the block's run resource.

An FMU instance is run-time state: it belongs to one run. Each FMU block
declares a run resource (:meth:`~blockrc.framework.block.LeafBlock.declare_run_resource`):
when a run starts the scheduler opens a :class:`RunInstances` for the block, its
callbacks reach it as ``x.resource`` and create their instances in it, and when
the run ends, fails or is interrupted the scheduler closes it, which terminates
and frees every instance it holds. A callback evaluated outside any run (a direct
call of the block's callback) gets ``x.resource = None`` and uses the block's own
:class:`RunInstances` for calls outside runs, freed by ``block.close()``.
"""

from __future__ import annotations

import threading
import weakref
from typing import Any, Callable, Hashable, Optional

from .instance import FmuInstance


class RunInstances:
    """Instances keyed within one run (e.g. by parameter set), freed together.

    Attributes
    ----------
    notes : dict
        Per-run bookkeeping of the block (e.g. the Co-Simulation instance made for
        the first hit's outputs).
    """

    def __init__(self) -> None:
        self._instances: dict[Hashable, FmuInstance] = {}
        self._lock = threading.Lock()
        self.notes: dict[Any, Any] = {}

    def get(self, key: Hashable) -> Optional[FmuInstance]:
        inst = self._instances.get(key)
        if inst is not None and inst.released:
            self._instances.pop(key, None)
            return None
        return inst

    def add(self, key: Hashable, make: Callable[[], FmuInstance]) -> FmuInstance:
        """Create the instance of ``key``."""
        with self._lock:
            inst = make()
            self._instances[key] = inst
            return inst

    def release(self, key: Hashable) -> None:
        inst = self._instances.pop(key, None)
        if inst is not None:
            inst.release()

    def release_all(self) -> None:
        for key in list(self._instances):
            self.release(key)
        self.notes.clear()

    def __len__(self) -> int:
        return sum(1 for i in self._instances.values() if not i.released)


class BlockRuns:
    """The live :class:`RunInstances` of one block (to count and close them), and
    the one used by calls outside a run."""

    def __init__(self) -> None:
        self._open: "weakref.WeakSet[RunInstances]" = weakref.WeakSet()
        self.outside = RunInstances()

    def open(self, start_time: float, params: Any) -> RunInstances:
        """The run resource's ``open``: a fresh set of instances for a new run."""
        run = RunInstances()
        self._open.add(run)
        return run

    def close(self, run: RunInstances) -> None:
        """The run resource's ``close``: terminate and free the run's instances."""
        run.release_all()
        self._open.discard(run)

    def of(self, resource: Optional[RunInstances]) -> RunInstances:
        """The instances of the run a callback belongs to (``x.resource``)."""
        return resource if resource is not None else self.outside

    def close_all(self) -> None:
        for run in list(self._open):
            self.close(run)
        self.outside.release_all()

    def __len__(self) -> int:
        return len(self.outside) + sum(len(run) for run in list(self._open))


__all__ = ["RunInstances", "BlockRuns"]
