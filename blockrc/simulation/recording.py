"""Which signals a run records: ``SimulationOptions(record=...)``.

``record=None`` keeps every signal. A sequence of names (exported outputs or
block outputs ``path.port``) keeps only those; the whole-run path then computes
only their rows at the recorded points (:mod:`~blockrc.simulation.unrolled`).
"""

from __future__ import annotations

from typing import Optional, Sequence

from ..errors import DiagramError
from ..framework.flat import FlatSystem


def recorded_signals(flat: FlatSystem, record: Optional[Sequence[str]]) -> Optional[tuple[int, ...]]:
    """The ids of the signals named in ``record``, in the flat order; None for every signal.

    Raises
    ------
    DiagramError
        A name is neither an exported output nor a block output; the error lists
        the exported outputs.
    """
    if record is None:
        return None
    ids = set()
    for name in record:
        try:
            ids.add(flat.signal(name).id)
        except DiagramError as exc:
            raise DiagramError(
                "record names an unknown signal", signal=name,
                expected="an exported output or a block output 'path.port'",
                outputs=", ".join(flat.outputs) or "none",
            ) from exc
    return tuple(sorted(ids))


def default_record(flat: FlatSystem, extra: Sequence[str] = ()) -> tuple[str, ...]:
    """The exported outputs of ``flat`` plus ``extra`` (a model's ``SIGNALS``), without repeats."""
    names = list(flat.outputs) + [n for n in extra if n not in flat.outputs]
    return tuple(dict.fromkeys(names))
