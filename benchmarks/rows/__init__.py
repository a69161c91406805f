"""One module per implementation of the RC run (a *row* of the benchmark table).

Every module defines ``NAME`` and ``prepare(run, grid, **options) -> Prepared``:
the set-up that is not timed (building a diagram, generating C).  The returned
object's ``simulate()`` runs the whole 45 s case once (the timed call) and
``q_on_grid(result)`` turns its result into ``q`` on ``grid``, shape
``(len(grid), 2)`` (not timed); ``notes`` says how the row was run and where
it differs from the case, if it does.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np


def _identity(result: Any) -> np.ndarray:
    return np.asarray(result)


@dataclass
class Prepared:
    """A row ready to be timed: ``simulate()`` is the timed call."""

    simulate: Callable[[], Any]
    notes: list[str] = field(default_factory=list)
    setup_s: float = 0.0
    q_on_grid: Callable[[Any], np.ndarray] = _identity
    max_repeats: int | None = None
