"""The real loop's convergence: the cycle-to-cycle (lifted) map of Fig. 2.

The nonlinear loop of Fig. 2 (the arm with friction, the inverse-dynamics PD
law with the controller's uncertain model, the B-spline generator, the FIR and
the internal model) is linearised along its *converged* periodic orbit
(:mod:`.periodic_orbit`, via-point errors zero). Two lifted maps follow.

**The loop as it runs (monodromy).** At tick ``k`` the library's scheme
(:func:`blockrc.systems.repetitive_control.repetitive_control`) computes, in
deviations from the orbit,

.. math::

    e_k = -C x_k, \\quad g_k = K_p e_k, \\quad y_k = g_{k-D} + y_{k-N},
    \\quad p_k = \\sum_{i=0}^{2r} h_i \\, y_{k-i},

    x_{k+1} = A_k x_k + B_k [p_k; p_{k-1}; \\dots; p_{k-d}],

with ``D = N - m - r`` the synchronising delay, ``y`` the internal model's
output (the correction of via-point ``k + m + r``) and ``A_k, B_k`` the CasADi
Jacobians of the span map. Stacking ``z_k = (x_k, p_{k-1..k-d}, y_{k-Y..k-1},
g_{k-D..k-1})`` gives ``z_{k+1} = S_k z_k``; the monodromy
``M = S_{N-1} ... S_0`` maps the loop's state from one cycle to the next. Its
spectral radius ``rho(M)`` is the asymptotic rate per cycle: any deviation,
hence the via-point error, decays like ``rho(M)^n`` over cycles ``n``.

**The steady-state lifted map (ILC view).** With the correction vector
``C`` of one cycle held, the periodic steady state has via-point errors
``E(C)``; ``G = dE/dC`` (``2N x 2N``, periodicity of the arm state eliminated)
is the lifted plant from via-point corrections to via-point errors, and
``Phi = I + K_p G`` the lifted error map of the update ``C <- C + K_p E``.
``rho(Phi)`` approximates ``rho(M)`` (it ignores that some corrections of a
cycle already act within the same cycle); ``||Phi||_2 < 1`` means the
via-point error vector decreases monotonically in the 2-norm from cycle to
cycle in this view.

**Rate.** ``rho(M)`` is the limit, as the cycles go to infinity, of the ratio
of successive per-cycle via-point errors; :mod:`.convergence` defines the
finite-window rates that are compared with simulation.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from ..case import PaperCase
from ...robots import ArmParameters
from ...splines import fir_coefficients
from ...systems.repetitive_control import rc_timing
from .arm_span_map import ArmSpanMap
from .periodic_orbit import OrbitProblem, PeriodicOrbit


@dataclass(frozen=True)
class LiftedMap:
    """Linearisation of the real loop along its converged orbit.

    Attributes
    ----------
    monodromy : ndarray
        ``M``, the cycle-to-cycle map of the loop's state (size ``4 + 2d + 2Y + 2D``).
    step_matrices : tuple of ndarray
        ``S_0, ..., S_{N-1}``: one tick each, ``M = S_{N-1} ... S_0``.
    spectral_radius : float
        ``rho(M)``: the predicted asymptotic rate of the via-point error per cycle.
    lifted_plant : ndarray, shape (2N, 2N)
        ``G = dE/dC`` at the periodic steady state (``vec`` order: joint fastest).
    error_map : ndarray, shape (2N, 2N)
        ``Phi = I + K_p G``.
    error_map_spectral_radius : float
        ``rho(Phi)``.
    norm2 : float
        ``||Phi||_2``.
    orbit : PeriodicOrbit
        The converged orbit.
    kp : float
        The learning gain.
    degree, r : int
        Spline degree and FIR truncation.
    fir_taps : ndarray
        ``h(-r..r)``.
    delay : int
        ``D = N - m - r``, the synchronising delay of the corrections.
    buffer_length : int
        ``Y = max(N, 2 r)``, the internal-model outputs kept in the state.
    """

    monodromy: np.ndarray
    step_matrices: tuple[np.ndarray, ...]
    spectral_radius: float
    lifted_plant: np.ndarray
    error_map: np.ndarray
    error_map_spectral_radius: float
    norm2: float
    orbit: PeriodicOrbit
    kp: float
    degree: int
    r: int
    fir_taps: np.ndarray
    delay: int
    buffer_length: int

    @property
    def asymptotic_rate(self) -> float:
        """``rho(M)``: the per-cycle decay factor of every deviation as cycles go to infinity."""
        return self.spectral_radius

    @property
    def n_points(self) -> int:
        return int(self.orbit.corrections.shape[1])

    @property
    def lag(self) -> int:
        return (self.degree + 1) // 2

    def deviation(
        self, k: int, x: np.ndarray, p_past: np.ndarray, y_past: np.ndarray, g_past: np.ndarray
    ) -> np.ndarray:
        """The state ``z_k`` (deviation from the orbit) at tick ``k``.

        Parameters
        ----------
        k : int
            Tick (``t = k T``); the orbit's phase is ``k mod N``.
        x : ndarray, shape (4,)
            ``(q, qd)(k T)``.
        p_past : ndarray, shape (d, 2)
            ``p_{k-1}, ..., p_{k-d}`` (the control points held before ``k``).
        y_past : ndarray, shape (Y, 2)
            The internal model's outputs ``y_{k-Y}, ..., y_{k-1}`` (oldest first).
        g_past : ndarray, shape (D, 2)
            ``K_p e_{k-D}, ..., K_p e_{k-1}`` as fed to the synchronising delay.
        """
        n, lag, r = self.n_points, self.lag, self.r
        orbit = self.orbit
        parts = [np.asarray(x, float) - orbit.states[k % n]]
        parts += [np.asarray(p_past[l - 1], float) - orbit.control_points[:, (k - l) % n] for l in range(1, self.degree + 1)]
        y_len = self.buffer_length
        parts += [
            np.asarray(y_past[j], float) - orbit.corrections[:, (k - y_len + j + lag + r) % n] for j in range(y_len)
        ]
        parts += [np.asarray(g_past[j], float) for j in range(self.delay)]
        return np.concatenate(parts)

    def propagate(self, z: np.ndarray, k: int, ticks: int) -> np.ndarray:
        """Via-point errors ``e_k, ..., e_{k+ticks-1}`` (shape ``(ticks, 2)``) of the linear loop from ``z_k``."""
        errors = np.empty((ticks, 2))
        z = np.asarray(z, dtype=float)
        for j in range(ticks):
            errors[j] = -z[0:2]
            z = self.step_matrices[(k + j) % self.n_points] @ z
        return errors


def _step_matrix(
    a: np.ndarray, b: np.ndarray, taps: np.ndarray, kp: float, n_points: int, degree: int, delay: int, y_len: int
) -> np.ndarray:
    """``S_k``: one tick of the linearised loop on ``z = (x, p_hist, y_buf, g_buf)``."""
    nx, nph, ny, ng = 4, 2 * degree, 2 * y_len, 2 * delay
    size = nx + nph + ny + ng
    ix, iph, iy, ig = 0, nx, nx + nph, nx + nph + ny
    eye = np.eye(size)
    x = eye[ix : ix + nx]
    p_hist = [eye[iph + 2 * j : iph + 2 * j + 2] for j in range(degree)]  # p_{k-1}, ..., p_{k-d}
    y_buf = [eye[iy + 2 * j : iy + 2 * j + 2] for j in range(y_len)]  # y_{k-Y}, ..., y_{k-1}
    g_buf = [eye[ig + 2 * j : ig + 2 * j + 2] for j in range(delay)]  # g_{k-D}, ..., g_{k-1}
    e = -x[0:2]
    g = kp * e
    d_k = g_buf[0] if delay else g
    y = d_k + y_buf[y_len - n_points]
    p = taps[0] * y
    for i in range(1, len(taps)):
        p = p + taps[i] * y_buf[y_len - i]
    window = np.vstack([p, *p_hist])
    x_next = a @ x + b @ window
    rows = [x_next, p, *p_hist[:-1], *y_buf[1:], y, *(g_buf[1:] + [g] if delay else [])]
    return np.vstack(rows)


def lifted_map(
    case: PaperCase, model: ArmParameters, kp: Optional[float] = None, r: Optional[int] = None,
    plant: Optional[ArmParameters] = None,
) -> LiftedMap:
    """Linearise the loop of Fig. 2 for the controller model ``model``.

    Parameters
    ----------
    case : PaperCase
        Via-points, ``T``, degree, FIR truncation and ``K_p`` (overridable).
    model : ArmParameters
        The controller's model (e.g. ``case.plant.with_uncertainty(gamma, seed)``).
    kp : float, optional
        Learning gain (default ``case.kp``).
    r : int, optional
        FIR truncation (default ``case.fir_r``).
    plant : ArmParameters, optional
        The true arm (default ``case.plant``, with friction).

    Returns
    -------
    LiftedMap
    """
    kp = case.kp if kp is None else float(kp)
    r = case.fir_r if r is None else int(r)
    d, n = case.degree, case.n_points
    taps = fir_coefficients(d, r)
    span = ArmSpanMap(plant or case.plant, model, d, case.knot_span_s)
    problem = OrbitProblem(span, case.via_points, taps)
    x_guess = np.concatenate([case.via_points[:, 0], np.zeros(2)])
    orbit = problem.converged_orbit(x_guess)
    delay = rc_timing(n, d, r).correction_delay
    y_len = max(n, 2 * r)
    steps = []
    for k in range(n):
        a, b = span.jacobians(orbit.states[k], np.asarray(span.window(orbit.control_points, k)).reshape(-1))
        steps.append(_step_matrix(a, b, taps, kp, n, d, delay, y_len))
    monodromy = steps[0]
    for s in steps[1:]:
        monodromy = s @ monodromy
    rho = float(np.max(np.abs(np.linalg.eigvals(monodromy))))
    # steady-state lifted plant: eliminate x0 by periodicity
    unknowns = np.concatenate([orbit.corrections.reshape(-1, order="F"), orbit.states[0]])
    _, jac = problem.residual(unknowns)
    jac = np.asarray(jac)
    j_pc, j_px = jac[:4, : 2 * n], jac[:4, 2 * n :]
    j_ec, j_ex = jac[4:, : 2 * n], jac[4:, 2 * n :]
    g = j_ec - j_ex @ np.linalg.solve(j_px, j_pc)
    phi = np.eye(2 * n) + kp * g
    return LiftedMap(
        monodromy=monodromy, step_matrices=tuple(steps), spectral_radius=rho, lifted_plant=g, error_map=phi,
        error_map_spectral_radius=float(np.max(np.abs(np.linalg.eigvals(phi)))),
        norm2=float(np.linalg.norm(phi, 2)), orbit=orbit, kp=kp, degree=d, r=r, fir_taps=taps, delay=delay,
        buffer_length=y_len,
    )


def geometric_rate(errors: np.ndarray, first: int, last: int) -> float:
    """``(v_last / v_first)^(1 / (last - first))`` for 1-based cycle numbers."""
    v = np.asarray(errors, dtype=float)
    return float((v[last - 1] / v[first - 1]) ** (1.0 / (last - first)))
