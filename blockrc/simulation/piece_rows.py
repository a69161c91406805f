"""The recorded rows of an interval that inner sample hits cut into pieces.

An interval integrated once with hits inside it (rule S10 of ``docs/semantics.md``)
is recorded piece by piece, from hit to hit. A row's signals are known when it is
added (the interval's own nodes before the first hit, the values just after a hit)
or depend on the held outputs of the last hit (the end of a piece, the interval's
nodes after a hit): those are evaluated together, in one call, when the pieces are
finished.
"""

from __future__ import annotations

from typing import Any, Optional

import numpy as np


class PieceRows:
    """Rows ``(time, continuous state, signals)`` of consecutive pieces, built in order."""

    def __init__(self) -> None:
        self.times: list[float] = []
        self.states: list[np.ndarray] = []
        self.signals: list[Optional[np.ndarray]] = []
        #: Samples per finished piece.
        self.sizes: list[int] = []
        self._pending: list[tuple[int, np.ndarray, np.ndarray]] = []  # (row, discrete state, held outputs)
        self._start = 0  # the first row of the piece being built

    def add(self, t: float, x: np.ndarray, signals: Optional[np.ndarray] = None,
            xd: Optional[np.ndarray] = None, held: Optional[np.ndarray] = None) -> None:
        """A row with its ``signals``, or one to evaluate later with the discrete state ``xd`` and ``held``."""
        if signals is None:
            assert xd is not None and held is not None
            self._pending.append((len(self.times), xd, held))
        self.times.append(t)
        self.states.append(x)
        self.signals.append(signals)

    def end_piece(self) -> None:
        """Close the piece made of the rows added since the last one."""
        self.sizes.append(len(self.times) - self._start)
        self._start = len(self.times)

    def arrays(self, engine: Any, data: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(times, states, signals, sizes)`` of the finished pieces, the pending rows
        evaluated by ``engine.signals_at_points`` (with the history, parameters and
        inputs of ``data``)."""
        rows = self._start
        if rows == 0:
            return np.zeros(0), np.zeros((0, 0)), np.zeros((0, 0)), np.zeros(0, dtype=int)
        if self._pending:
            index = [i for i, _, _ in self._pending if i < rows]
            if index:
                done = engine.signals_at_points(
                    np.array([self.times[i] for i in index]), np.array([self.states[i] for i in index]),
                    np.array([xd for i, xd, _ in self._pending if i < rows]),
                    np.array([held for i, _, held in self._pending if i < rows]), data,
                )
                for i, row in zip(index, done):
                    self.signals[i] = row
        times = np.array(self.times[:rows])
        states = np.array(self.states[:rows]).reshape(rows, -1)
        signals = np.array(self.signals[:rows]).reshape(rows, -1)
        return times, states, signals, np.array(self.sizes, dtype=int)


__all__ = ["PieceRows"]
