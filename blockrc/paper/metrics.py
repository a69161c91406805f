"""The errors the paper reports, measured on a simulation result."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Optional

import numpy as np

from ..simulation import SimulationResult
from ..splines import periodic_bspline
from .case import PaperCase


@dataclass(frozen=True)
class CaseMetrics:
    """Errors of one run (case-file definitions).

    Attributes
    ----------
    max_error : float
        max over the measured cycle and both joints of ``|q*(t) - q(t)|`` [rad],
        ``q*`` the exact interpolating spline, on a grid of 40 points per span.
    via_error : float
        max over the via-points of the measured cycle of ``|q*_k - q(t_k)|`` [rad].
    via_error_per_cycle : tuple of float
        The via-point error of every cycle.
    """

    max_error: float
    via_error: float
    via_error_per_cycle: tuple[float, ...]


def measure(
    result: SimulationResult, case: PaperCase, output: str = "q", points_per_span: int = 40,
    reference: Optional[Callable[[np.ndarray], np.ndarray]] = None,
) -> CaseMetrics:
    """Measure ``max_error``, ``via_error`` and the per-cycle via-point errors.

    ``reference`` is ``q*``, :func:`reference_spline` of ``case`` (made here when
    not given; pass it to measure many runs of one case).
    """
    T, N, tau = case.knot_span_s, case.n_points, case.period_s
    ref = reference if reference is not None else reference_spline(case)
    last = case.cycles - 1
    t = np.linspace(last * tau, (last + 1) * tau, N * points_per_span + 1)
    t_via = [(c * N + np.arange(N)) * T for c in range(case.cycles)]
    samples = result.sample(output, np.concatenate(t_via + [t]))  # one pass over the result
    per_cycle = []
    for c in range(case.cycles):
        q_k = samples[c * N : (c + 1) * N]
        per_cycle.append(float(np.max(np.abs(case.via_points.T - q_k))))
    q = samples[case.cycles * N :]
    max_error = float(np.max(np.abs(np.asarray(ref(t)).T - q)))
    return CaseMetrics(max_error, per_cycle[-1], tuple(per_cycle))


def reference_spline(case: PaperCase) -> Callable[[np.ndarray], np.ndarray]:
    """``q*(t)``: the exact interpolating spline of the via-points [rad]."""
    return periodic_bspline(case.exact_control_points, case.degree, case.knot_span_s)
