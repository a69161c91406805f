"""Periodic orbits of the repetitive arm loop (Fig. 2), by Newton's method.

With the corrections ``c_k`` (one per via-point, cyclic) the control point held
on ``[k T, (k + 1) T)`` is (eq. 3, with the loop's synchronising delays)

.. math::

    p_k = \\sum_{|i| \\le r} h(i) \\, (q^\\star + c)_{k + m - i},

and the arm evolves span by span, ``x_{k+1} = F(x_k, [p_k, ..., p_{k-d}])``
(:mod:`.arm_span_map`). A periodic orbit is a pair ``(c, x_0)`` with
``x_N = x_0``. The *converged* orbit of the repetitive loop is the one with zero
via-point errors, ``q(k T) = q^\\star_k`` for ``k = 0..N-1``: ``2 N + 4``
equations in ``2 N + 4`` unknowns, solved by Newton's method with the exact
Jacobian of the composed CasADi span maps.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ...errors import SolverError
from .arm_span_map import ArmSpanMap


def circulant_fir(taps: np.ndarray, n_points: int, lag: int) -> np.ndarray:
    """Matrix ``Hc`` with ``p_k = sum_j Hc[k, j] v_j``: ``p_k = sum_i h(i) v_{(k + m - i) mod N}``."""
    r = (len(taps) - 1) // 2
    hc = np.zeros((n_points, n_points))
    for k in range(n_points):
        for i, h in zip(range(-r, r + 1), taps):
            hc[k, (k + lag - i) % n_points] += h
    return hc


@dataclass(frozen=True)
class PeriodicOrbit:
    """A periodic orbit of the loop: corrections, control points, arm states.

    Attributes
    ----------
    corrections : ndarray, shape (2, N)
        ``c_k`` [rad], aligned with the via-points.
    control_points : ndarray, shape (2, N)
        ``p_k`` [rad], held on ``[k T, (k + 1) T)``.
    states : ndarray, shape (N + 1, 4)
        ``x_k = (q, qd)(k T)``, ``states[N] == states[0]``.
    via_errors : ndarray, shape (2, N)
        ``q*_k - q(k T)`` [rad].
    newton_steps : int
        Newton iterations used.
    """

    corrections: np.ndarray
    control_points: np.ndarray
    states: np.ndarray
    via_errors: np.ndarray
    newton_steps: int


class OrbitProblem:
    """The cycle of the arm loop as CasADi functions of ``(c, x0)``.

    Parameters
    ----------
    span_map : ArmSpanMap
        One span of the arm loop.
    via_points : ndarray, shape (2, N)
        ``q*_k``.
    taps : ndarray
        ``h(-r..r)`` of the FIR.
    """

    def __init__(self, span_map: ArmSpanMap, via_points: np.ndarray, taps: np.ndarray) -> None:
        self.span_map = span_map
        self.via_points = np.asarray(via_points, dtype=float)
        n = self.n_points = self.via_points.shape[1]
        self.lag = (span_map.degree + 1) // 2
        self.fir_matrix = circulant_fir(np.asarray(taps, dtype=float), n, self.lag)
        c = ca.MX.sym("c", 2, n)
        x0 = ca.MX.sym("x0", 4)
        p = ca.mtimes(ca.DM(self.via_points) + c, ca.DM(self.fir_matrix.T))
        x = x0
        qs = []
        for k in range(n):
            qs.append(x[0:2])
            x = span_map.step(x, span_map.window(p, k))
        errors = ca.DM(self.via_points) - ca.horzcat(*qs)
        residual = ca.vertcat(x - x0, ca.vec(errors))
        unknowns = ca.vertcat(ca.vec(c), x0)
        self.residual = ca.Function("orbit_residual", [unknowns], [residual, ca.jacobian(residual, unknowns)])

    def control_points(self, corrections: np.ndarray) -> np.ndarray:
        """``p = Hc (q* + c)`` per joint."""
        return (self.via_points + corrections) @ self.fir_matrix.T

    def trajectory(self, corrections: np.ndarray, x0: np.ndarray) -> np.ndarray:
        """States ``x_0..x_N`` for the given corrections and start."""
        p = self.control_points(corrections)
        xs = [np.asarray(x0, dtype=float)]
        for k in range(self.n_points):
            xs.append(np.asarray(self.span_map.step(xs[-1], self.span_map.window(p, k))).reshape(-1))
        return np.array(xs)

    def periodic_state(self, corrections: np.ndarray, x_guess: np.ndarray, tol: float = 1e-12) -> np.ndarray:
        """``x_0`` with ``x_N = x_0`` for fixed corrections (Newton on the 4 periodicity equations)."""
        n = self.n_points
        c = np.asarray(corrections, dtype=float).reshape(-1, order="F")
        x0 = np.asarray(x_guess, dtype=float)
        for _ in range(20):
            res, jac = (np.asarray(v) for v in self.residual(np.concatenate([c, x0])))
            dx = np.linalg.solve(jac[:4, 2 * n :], -res.reshape(-1)[:4])
            x0 = x0 + dx
            if np.max(np.abs(dx)) < tol:
                return x0
        raise SolverError("Newton's method did not find the periodic arm state", found=f"last step {np.max(np.abs(dx)):.3g}")

    def converged_orbit(self, x_guess: np.ndarray, tol: float = 1e-12, max_steps: int = 20) -> PeriodicOrbit:
        """The periodic orbit with zero via-point errors (Newton from ``c = 0``)."""
        n = self.n_points
        z = np.concatenate([np.zeros(2 * n), np.asarray(x_guess, dtype=float)])
        for step in range(1, max_steps + 1):
            res, jac = (np.asarray(v) for v in self.residual(z))
            dz = np.linalg.solve(jac, -res.reshape(-1))
            z = z + dz
            if np.max(np.abs(dz)) < tol:
                break
        else:
            raise SolverError(
                "Newton's method did not find the converged periodic orbit", found=f"last step {np.max(np.abs(dz)):.3g}",
                hint="the loop may not converge for this model (large uncertainty?)",
            )
        corrections = z[: 2 * n].reshape(2, n, order="F")
        states = self.trajectory(corrections, z[2 * n :])
        errors = self.via_points - states[:-1, 0:2].T
        return PeriodicOrbit(corrections, self.control_points(corrections), states, errors, step)
