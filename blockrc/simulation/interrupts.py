"""Ctrl-C during a run: stop cleanly between two steps of the scheduler.

A SIGINT that arrives while CasADi or SUNDIALS is computing must not surface in
the middle of their C code (where it becomes a solver failure, a SWIG error or
is lost). While a run advances, :class:`InterruptGuard` replaces Python's default
SIGINT handler with one that only records the request; the scheduler calls
:meth:`InterruptGuard.check` between instants and intervals, which raises
``KeyboardInterrupt`` there -- the run's resources are then closed and the
samples so far are kept in ``partial_result``. A second Ctrl-C raises at once.

The guard only acts in the main thread and only when the default handler is
installed (a program with its own SIGINT handler keeps it).
"""

from __future__ import annotations

import signal
import threading
from types import FrameType
from typing import Any, Optional


class InterruptGuard:
    """Defers SIGINT to the next :meth:`check` (see the module docstring)."""

    def __init__(self) -> None:
        self.requested = False
        self._previous: Any = None
        self._active = False

    def __enter__(self) -> "InterruptGuard":
        if threading.current_thread() is threading.main_thread() and signal.getsignal(signal.SIGINT) is signal.default_int_handler:
            self._previous = signal.signal(signal.SIGINT, self._handle)
            self._active = True
        return self

    def _handle(self, signum: int, frame: Optional[FrameType]) -> None:
        if self.requested:  # the second Ctrl-C: do not wait any longer
            raise KeyboardInterrupt
        self.requested = True

    def check(self) -> None:
        """Raise ``KeyboardInterrupt`` if Ctrl-C was pressed since the run started."""
        if self.requested:
            self.requested = False
            raise KeyboardInterrupt

    def __exit__(self, *exc: object) -> None:
        if self._active:
            signal.signal(signal.SIGINT, self._previous)
            self._active = False
        if self.requested and exc[0] is None:
            self.requested = False
            raise KeyboardInterrupt


__all__ = ["InterruptGuard"]
