"""The one place where the analysis calls the fused functions of a diagram.

:class:`~blockrc.simulation.evaluation.FusedSystem` gives the continuous part
(``ode_fn``, ``signals_fn``) and the sample instants (``event_fn``). Every call
from :mod:`blockrc.analysis` goes through these two functions, which take the
full argument list ``(t, xc, xd, held, hist, p, ext)``, so a change of the
fused functions' signatures is one edit here.
"""

from __future__ import annotations

from typing import Any

from ..simulation.evaluation import FusedSystem


def continuous_part(fused: FusedSystem, t: Any, xc: Any, xd: Any, held: Any, hist: Any, p: Any, ext: Any) -> tuple[Any, Any]:
    """``(xdot, signals)`` of the continuous part at these arguments (numeric or CasADi)."""
    return fused.ode_fn(t, xc, xd, held, hist, p, ext), fused.signals_fn(t, xc, xd, held, hist, p, ext)


def sample_instant(
    fused: FusedSystem, hitting: frozenset[int], t: Any, xc: Any, xd: Any, held: Any, hist: Any, p: Any, ext: Any
) -> tuple[Any, Any, Any]:
    """``(signals, xd_next, held_next)`` of the sample instant where the rates ``hitting`` fire."""
    return fused.event_fn(hitting)(t, xc, xd, held, hist, p, ext)
