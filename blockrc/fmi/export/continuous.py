"""The diagram's continuous part as the export calls it.

:func:`continuous_part` (and :func:`fingerprint`) are the one place in
``blockrc/fmi/export`` that unpacks, calls or reads ``FusedSystem.signals_fn`` /
``ode_fn``. Everything the export
generates from them (the C functions ``signals``, ``ode``, ``signal_rates``,
``directional``, ``adjoint``, the model structure) uses the argument order
``(t, xc, xd, held, hist, p, ext)`` of :data:`ARGUMENT_NAMES`, whatever order
the fused functions take.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca

from ...simulation.evaluation import FusedSystem

#: Argument names of every generated continuous-part function, in order.
ARGUMENT_NAMES = ("t", "xc", "xd", "held", "hist", "p", "ext")


@dataclass(frozen=True)
class ContinuousPart:
    """Symbols of the run-time vectors and the expressions of signals and state derivative."""

    t: Any
    xc: Any
    xd: Any
    held: Any
    hist: Any
    p: Any
    ext: Any
    signals: Any
    xdot: Any

    @property
    def arguments(self) -> list[Any]:
        """The symbols in the order of :data:`ARGUMENT_NAMES`."""
        return [self.t, self.xc, self.xd, self.held, self.hist, self.p, self.ext]


def continuous_part(fused: FusedSystem) -> ContinuousPart:
    """Signals and state derivative of ``fused`` as expressions of fresh symbols."""
    t, xc, xd, held, hist, p, ext = fused.signals_fn.sx_in()
    signals = fused.signals_fn(t, xc, xd, held, hist, p, ext)
    xdot = fused.ode_fn(t, xc, xd, held, hist, p, ext)
    return ContinuousPart(t, xc, xd, held, hist, p, ext, signals, xdot)


def fingerprint(fused: FusedSystem) -> str:
    """Serialized signals and ode functions (for the instantiation token)."""
    return fused.signals_fn.serialize() + fused.ode_fn.serialize()
