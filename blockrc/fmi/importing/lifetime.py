"""Which run a callback belongs to, and freeing FMU instances with their run.

Block callbacks are pure ``f(t, x, u, p)`` and do not see the run they belong
to, while an FMU instance is run-time state: it must belong to one run (one
:class:`~blockrc.simulation.simulator.Simulator`) and be freed when that run ends.
Until the scheduler offers a resource hook (see ``docs/fmi-import.md``),
:func:`current_run` finds the Simulator whose method is on the call stack, and
:class:`RunInstances` frees an instance with a ``weakref.finalize`` on that
Simulator: when the run is dropped (normally right after ``simulate`` returns, or
when its exception is cleared) the instance is terminated and freed. At
interpreter exit, finalizers run as well.
"""

from __future__ import annotations

import sys
import threading
import weakref
from typing import Any, Callable, Hashable, Optional

from .instance import FmuInstance

_CODES: Optional[frozenset[Any]] = None


def _simulator_codes() -> frozenset[Any]:
    global _CODES
    if _CODES is None:
        from ...simulation.simulator import Simulator

        _CODES = frozenset(
            f.__code__ for f in vars(Simulator).values() if callable(f) and hasattr(f, "__code__")
        )
    return _CODES


def current_run() -> Optional[Any]:
    """The Simulator whose method is on the call stack, or None."""
    codes = _simulator_codes()
    frame = sys._getframe(1)
    while frame is not None:
        if frame.f_code in codes:
            return frame.f_locals.get("self")
        frame = frame.f_back
    return None


class RunInstances:
    """The FMU instances of one block, one per run key, freed with their run.

    This is a registry of run-time resources, keyed by run, not run state of the
    block: two runs never share an entry.
    """

    def __init__(self) -> None:
        self._instances: dict[Hashable, FmuInstance] = {}
        self._lock = threading.Lock()

    def get(self, key: Hashable) -> Optional[FmuInstance]:
        inst = self._instances.get(key)
        if inst is not None and inst.released:
            self._instances.pop(key, None)
            return None
        return inst

    def add(self, key: Hashable, make: Callable[[], FmuInstance], owner: Optional[Any]) -> FmuInstance:
        """Create the instance of ``key`` and free it when ``owner`` (a run) is collected."""
        with self._lock:
            inst = make()
            self._instances[key] = inst
            if owner is not None:
                weakref.finalize(owner, self.release, key)
            return inst

    def release(self, key: Hashable) -> None:
        inst = self._instances.pop(key, None)
        if inst is not None:
            inst.release()

    def release_all(self) -> None:
        for key in list(self._instances):
            self.release(key)

    def __len__(self) -> int:
        return sum(1 for i in self._instances.values() if not i.released)


__all__ = ["current_run", "RunInstances"]
