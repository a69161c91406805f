"""Predicted against simulated convergence of the real loop (Fig. 2).

The *rate* of a run is the geometric mean of the ratios of successive
per-cycle via-point errors ``v_n`` (``CaseMetrics.via_error_per_cycle``: max
over the cycle's via-points and both joints of ``|q*_k - q(k T)|``) over the
cycles ``a..b``:

.. math::

    \\text{rate}_{a..b} = (v_b / v_a)^{1 / (b - a)}.

Three numbers predict it from the lifted map of :mod:`.lifted_map`:

* ``spectral_radius`` ``rho(M)``: the limit of the rate as ``a, b -> infinity``.
  For the paper's loop the monodromy has a *cluster* of eigenvalues of nearly
  equal modulus (complex pairs) and is far from normal, so finite windows
  beat and overshoot ``rho(M)`` by tens of percent before the error reaches the
  integrator's noise floor; ``rho(M)`` is the asymptotic statement only.
* ``predicted_rate``: the linear lifted model, started from the loop's state at
  the first tick of cycle ``a`` (the arm state and the discrete loop's
  buffers, read from the simulation), propagated tick by tick through cycles
  ``a..b``; the rate of the predicted errors. This is what is compared with the
  simulation (acceptance: within 10 %).
* ``a_priori_rate``: the same linear model started when learning starts, from
  the PD loop's periodic orbit and empty corrections -- no simulation input at
  all. The first learning cycle moves far from the converged orbit (via errors
  up to 0.5 rad for gamma = 0.5), so this is less accurate.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any, Optional

import numpy as np

from ..case import PaperCase
from ..runs import run_case
from ...simulation import SimulationOptions, SimulationResult
from .arm_span_map import ArmSpanMap
from .lifted_map import LiftedMap, lifted_map
from .periodic_orbit import OrbitProblem


def geometric_rate(errors: Any, first: int, last: int) -> float:
    """``(v_last / v_first)^(1 / (last - first))``, cycles numbered from 1."""
    v = np.asarray(errors, dtype=float)
    return float((v[last - 1] / v[first - 1]) ** (1.0 / (last - first)))


@dataclass(frozen=True)
class LoopHistory:
    """The discrete loop's signals at every tick ``k = 0..K`` of a run.

    Attributes
    ----------
    x : ndarray, shape (K + 1, 4)
        ``(q, qd)(k T)`` from the simulation.
    e, g, y, p : ndarray, shape (K + 1, 2)
        Via-point error, gated gain output ``K_p e`` (zero before learning), the
        internal model's output and the control point, rebuilt from ``e`` with the
        loop's own equations (``y_k = g_{k-D} + y_{k-N}``,
        ``p_k = sum_i h_i (q* + y)_{k-i}`` with ``q*`` read ``m + r`` ahead).
    """

    x: np.ndarray
    e: np.ndarray
    g: np.ndarray
    y: np.ndarray
    p: np.ndarray


def loop_history(result: SimulationResult, case: PaperCase, lifted: LiftedMap) -> LoopHistory:
    """Sample a simulated RC run at its ticks and rebuild the discrete loop's buffers."""
    n, T = case.n_points, case.knot_span_s
    ticks = case.cycles * n
    t_k = np.arange(ticks + 1) * T
    q = np.asarray(result.sample("q", t_k), dtype=float)
    qd = np.asarray(result.sample("qd", t_k), dtype=float)
    e = case.via_points[:, np.arange(ticks + 1) % n].T - q
    k_on = (case.rc_on_cycle - 1) * n
    g = np.where((np.arange(ticks + 1) >= k_on)[:, None], lifted.kp * e, 0.0)
    advance = lifted.lag + lifted.r
    y = np.zeros_like(e)
    p = np.zeros_like(e)
    taps = lifted.fir_taps
    for k in range(ticks + 1):
        y[k] = (g[k - lifted.delay] if k >= lifted.delay else 0.0) + (y[k - n] if k >= n else 0.0)
        p[k] = sum(
            taps[i] * (case.via_points[:, (k - i + advance) % n] + (y[k - i] if k >= i else 0.0))
            for i in range(taps.size)
        )
    return LoopHistory(np.hstack([q, qd]), e, g, y, p)


def _state_from_history(lifted: LiftedMap, history: LoopHistory, k: int) -> np.ndarray:
    d, y_len, delay = lifted.degree, lifted.buffer_length, lifted.delay
    return lifted.deviation(
        k, history.x[k], history.p[k - d : k][::-1], history.y[k - y_len : k], history.g[k - delay : k]
    )


def _per_cycle(errors: np.ndarray, n: int) -> np.ndarray:
    return np.abs(errors).reshape(-1, 2 * n).max(axis=1)


@dataclass(frozen=True)
class RateComparison:
    """Lifted-map prediction against simulation for one uncertainty draw.

    Attributes
    ----------
    gamma, seed, kp : float, int, float
        The case.
    spectral_radius, norm2, error_map_spectral_radius : float
        ``rho(M)``, ``||Phi||_2``, ``rho(Phi)`` (:class:`~.lifted_map.LiftedMap`).
    predicted_rate, a_priori_rate, simulated_rate : float
        Rates over cycles ``first..last`` (module docstring).
    first_cycle, last_cycle : int
        The fitted window (1-based cycles).
    simulated_errors : tuple of float
        ``v_n`` of the simulation, every cycle.
    predicted_errors, a_priori_errors : tuple of float
        ``v_n`` of the linear predictions for cycles ``first..last`` and
        ``rc_on..last``.
    lifted : LiftedMap or None
        The lifted map itself (not serialised).
    """

    gamma: float
    seed: int
    kp: float
    spectral_radius: float
    norm2: float
    error_map_spectral_radius: float
    predicted_rate: float
    a_priori_rate: float
    simulated_rate: float
    first_cycle: int
    last_cycle: int
    simulated_errors: tuple[float, ...]
    predicted_errors: tuple[float, ...]
    a_priori_errors: tuple[float, ...]
    lifted: Optional[LiftedMap] = field(default=None, repr=False, compare=False)

    @property
    def relative_difference(self) -> float:
        """``|predicted - simulated| / simulated``."""
        return abs(self.predicted_rate - self.simulated_rate) / self.simulated_rate

    def to_dict(self) -> dict[str, Any]:
        out = {k: v for k, v in asdict(self).items() if k != "lifted"}
        for key in ("simulated_errors", "predicted_errors", "a_priori_errors"):
            out[key] = list(out[key])
        return out


def a_priori_errors(case: PaperCase, lifted: LiftedMap, span: ArmSpanMap, last: int) -> np.ndarray:
    """Per-cycle via errors of the linear loop from the start of learning (cycles rc_on..last)."""
    n, d = case.n_points, case.degree
    problem = OrbitProblem(span, case.via_points, lifted.fir_taps)
    zero = np.zeros_like(case.via_points)
    x0 = problem.periodic_state(zero, lifted.orbit.states[0])
    p_pd = problem.control_points(zero)
    k_on = (case.rc_on_cycle - 1) * n
    p_past = np.array([p_pd[:, (k_on - l) % n] for l in range(1, d + 1)])
    z = lifted.deviation(k_on, x0, p_past, np.zeros((lifted.buffer_length, 2)), np.zeros((lifted.delay, 2)))
    errors = lifted.propagate(z, k_on, (last - case.rc_on_cycle + 1) * n)
    return _per_cycle(errors, n)


def compare_rates(
    case: PaperCase, gamma: float, seed: int, first: int = 6, last: int = 10,
    options: Optional[SimulationOptions] = None,
) -> RateComparison:
    """Predict the via-point error decay of one RC run and simulate it.

    Parameters
    ----------
    case : PaperCase
        The case (its ``cycles`` is raised to ``last`` if smaller).
    gamma, seed : float, int
        Uncertainty level and draw of the controller's model.
    first, last : int
        Cycles (1-based) of the fitted window, ``rc_on_cycle < first < last``.
    options : SimulationOptions, optional
        For the simulation (default: the paper runs' options).

    Returns
    -------
    RateComparison
    """
    from ...errors import ParameterError

    if not case.rc_on_cycle < first < last:
        raise ParameterError(
            "the fitted window must start after learning starts", parameter="first",
            expected=f"{case.rc_on_cycle} < first < last", found=f"first={first}, last={last}",
        )
    if case.cycles < last:
        case = case.with_(cycles=last)
    model = case.plant.with_uncertainty(gamma, seed)
    lifted = lifted_map(case, model)
    run, result = run_case(case, "rc", gamma, seed, options=options, keep_result=True)
    assert result is not None
    simulated = np.asarray(run.metrics.via_error_per_cycle)
    history = loop_history(result, case, lifted)
    n = case.n_points
    k0 = (first - 1) * n
    predicted = _per_cycle(lifted.propagate(_state_from_history(lifted, history, k0), k0, (last - first + 1) * n), n)
    span = ArmSpanMap(case.plant, model, case.degree, case.knot_span_s)
    prior = a_priori_errors(case, lifted, span, last)
    prior_full = np.concatenate([simulated[: case.rc_on_cycle - 1], prior])
    return RateComparison(
        gamma=float(gamma), seed=int(seed), kp=lifted.kp, spectral_radius=lifted.spectral_radius,
        norm2=lifted.norm2, error_map_spectral_radius=lifted.error_map_spectral_radius,
        predicted_rate=float((predicted[-1] / predicted[0]) ** (1.0 / (last - first))),
        a_priori_rate=geometric_rate(prior_full, first, last),
        simulated_rate=geometric_rate(simulated, first, last), first_cycle=first, last_cycle=last,
        simulated_errors=tuple(float(v) for v in simulated), predicted_errors=tuple(float(v) for v in predicted),
        a_priori_errors=tuple(float(v) for v in prior), lifted=lifted,
    )
