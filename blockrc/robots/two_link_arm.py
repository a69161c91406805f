"""Dynamics of the two-link planar arm (paper Sec. 4, eq. 14).

The case file's equations, ``q = (q1, q2)`` [rad], ``q1`` from the +x axis,
gravity along -y::

    M11 = J1 + m1 lc1^2 + J2 + m2 (l1^2 + lc2^2 + 2 l1 lc2 cos q2)
    M12 = M21 = J2 + m2 (lc2^2 + l1 lc2 cos q2)
    M22 = J2 + m2 lc2^2
    h   = -m2 l1 lc2 sin q2
    C   = [[h qd2, h (qd1 + qd2)], [-h qd1, 0]]
    g   = [(m1 lc1 + m2 l1) g0 cos q1 + m2 lc2 g0 cos(q1 + q2), m2 lc2 g0 cos(q1 + q2)]
    M(q) qdd + C(q, qd) qd + g(q) + D qd = tau,   D = diag(d1, d2)

Every builder takes CasADi expressions (SX, MX) or numbers for the signals,
and an :class:`~blockrc.robots.parameters.ArmParameters` (numbers) or an
:class:`~blockrc.robots.parameters.ArmSymbols` (symbols) for the parameters,
and returns a CasADi expression (a ``DM`` when everything is numeric).
"""

from __future__ import annotations

from typing import Any

import casadi as ca

from ..errors import ParameterError
from ._signals import as_pair, casadi_errors
from .parameters import ArmParameterLike


def mass_matrix(q: Any, p: ArmParameterLike) -> Any:
    """Inertia matrix ``M(q)`` of eq. (14) [kg m^2].

    Parameters
    ----------
    q : casadi expression or array_like
        Joint angles [rad], 2 entries.
    p : ArmParameters or ArmSymbols
        Arm parameters.

    Returns
    -------
    casadi.SX, casadi.MX or casadi.DM
        ``M(q)``, 2 x 2, symmetric positive definite.
    """
    q = as_pair(q, "q")
    (j1, j2), (m1, m2), (lc1, lc2), (l1, _) = p.J, p.m, p.lc, p.l
    with casadi_errors("mass_matrix"):
        c2 = ca.cos(q[1])
        m11 = j1 + m1 * lc1**2 + j2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * c2)
        m12 = j2 + m2 * (lc2**2 + l1 * lc2 * c2)
        m22 = j2 + m2 * lc2**2
        return ca.vertcat(ca.horzcat(m11, m12), ca.horzcat(m12, m22))


def coriolis_matrix(q: Any, qd: Any, p: ArmParameterLike) -> Any:
    """Coriolis and centrifugal matrix ``C(q, qd)`` of eq. (14).

    Parameters
    ----------
    q : casadi expression or array_like
        Joint angles [rad], 2 entries.
    qd : casadi expression or array_like
        Joint velocities [rad/s], 2 entries.
    p : ArmParameters or ArmSymbols
        Arm parameters.

    Returns
    -------
    casadi.SX, casadi.MX or casadi.DM
        ``C``, 2 x 2 [kg m^2/s]; ``dM/dt - 2 C`` is skew-symmetric.
    """
    q, qd = as_pair(q, "q"), as_pair(qd, "qd")
    with casadi_errors("coriolis_matrix"):
        h = -p.m[1] * p.l[0] * p.lc[1] * ca.sin(q[1])
        return ca.vertcat(ca.horzcat(h * qd[1], h * (qd[0] + qd[1])), ca.horzcat(-h * qd[0], 0))


def gravity_vector(q: Any, p: ArmParameterLike) -> Any:
    """Gravity torques ``g(q)`` of eq. (14) [N m].

    Parameters
    ----------
    q : casadi expression or array_like
        Joint angles [rad], 2 entries.
    p : ArmParameters or ArmSymbols
        Arm parameters.

    Returns
    -------
    casadi.SX, casadi.MX or casadi.DM
        ``g(q)``, 2 x 1, the gradient of :func:`potential_energy`.
    """
    q = as_pair(q, "q")
    (m1, m2), (lc1, lc2), (l1, _), g0 = p.m, p.lc, p.l, p.g0
    with casadi_errors("gravity_vector"):
        second = m2 * lc2 * g0 * ca.cos(q[0] + q[1])
        return ca.vertcat((m1 * lc1 + m2 * l1) * g0 * ca.cos(q[0]) + second, second)


def potential_energy(q: Any, p: ArmParameterLike) -> Any:
    """Gravitational potential energy ``V(q)`` [J], zero at ``q = 0``.

    Parameters
    ----------
    q : casadi expression or array_like
        Joint angles [rad], 2 entries.
    p : ArmParameters or ArmSymbols
        Arm parameters.

    Returns
    -------
    casadi.SX, casadi.MX or casadi.DM
        ``(m1 lc1 + m2 l1) g0 sin q1 + m2 lc2 g0 sin(q1 + q2)``, with
        ``dV/dq = g(q)``.
    """
    q = as_pair(q, "q")
    (m1, m2), (lc1, lc2), (l1, _), g0 = p.m, p.lc, p.l, p.g0
    with casadi_errors("potential_energy"):
        return (m1 * lc1 + m2 * l1) * g0 * ca.sin(q[0]) + m2 * lc2 * g0 * ca.sin(q[0] + q[1])


def kinetic_energy(q: Any, qd: Any, p: ArmParameterLike) -> Any:
    """Kinetic energy ``qd^T M(q) qd / 2`` [J].

    Parameters
    ----------
    q : casadi expression or array_like
        Joint angles [rad], 2 entries.
    qd : casadi expression or array_like
        Joint velocities [rad/s], 2 entries.
    p : ArmParameters or ArmSymbols
        Arm parameters.

    Returns
    -------
    casadi.SX, casadi.MX or casadi.DM
        The kinetic energy, scalar.
    """
    qd = as_pair(qd, "qd")
    inertia = mass_matrix(q, p)
    with casadi_errors("kinetic_energy"):
        return 0.5 * ca.mtimes([qd.T, inertia, qd])


def friction_torque(qd: Any, p: ArmParameterLike) -> Any:
    """Viscous joint friction ``D qd`` [N m].

    Parameters
    ----------
    qd : casadi expression or array_like
        Joint velocities [rad/s], 2 entries.
    p : ArmParameters or ArmSymbols
        Arm parameters (``d``).

    Returns
    -------
    casadi.SX, casadi.MX or casadi.DM
        ``(d1 qd1, d2 qd2)``, 2 x 1.
    """
    qd = as_pair(qd, "qd")
    with casadi_errors("friction_torque"):
        return ca.vertcat(p.d[0] * qd[0], p.d[1] * qd[1])


def forward_dynamics(q: Any, qd: Any, tau: Any, p: ArmParameterLike) -> Any:
    """Joint accelerations of the plant, eq. (14) with friction.

    Parameters
    ----------
    q : casadi expression or array_like
        Joint angles [rad], 2 entries.
    qd : casadi expression or array_like
        Joint velocities [rad/s], 2 entries.
    tau : casadi expression or array_like
        Joint torques [N m], 2 entries.
    p : ArmParameters or ArmSymbols
        Plant parameters (``d = 0`` for a frictionless arm).

    Returns
    -------
    casadi.SX, casadi.MX or casadi.DM
        ``qdd = M^-1 (tau - C qd - g - D qd)`` [rad/s^2], 2 x 1.
    """
    tau, qd_col = as_pair(tau, "tau"), as_pair(qd, "qd")
    with casadi_errors("forward_dynamics"):
        bias = ca.mtimes(coriolis_matrix(q, qd, p), qd_col) + gravity_vector(q, p) + friction_torque(qd, p)
        return ca.solve(mass_matrix(q, p), tau - bias)


def input_affine_form(x: Any, p: ArmParameterLike) -> tuple[Any, Any, Any]:
    """The arm as the input-affine system of eq. (5)-(6), MIMO.

    Parameters
    ----------
    x : casadi.SX or casadi.MX
        State ``(q1, q2, qd1, qd2)``, 4 x 1.
    p : ArmParameters or ArmSymbols
        Parameters (friction included when ``d != 0``).

    Returns
    -------
    f : casadi.SX or casadi.MX
        ``(qd, -M^-1 (C qd + g + D qd))``, 4 x 1.
    g : casadi.SX or casadi.MX
        ``(0, M^-1)``, 4 x 2; the input is ``u = tau``.
    h : casadi.SX or casadi.MX
        ``y = q``, 2 x 1.
    """
    if not isinstance(x, (ca.SX, ca.MX)) or x.numel() != 4:
        raise ParameterError(
            "the arm state must be a CasADi vector of 4 entries",
            parameter="x",
            expected="(q1, q2, qd1, qd2)",
            found=f"{type(x).__name__} {getattr(x, 'shape', '')}",
        )
    q, qd = x[0:2], x[2:4]
    with casadi_errors("input_affine_form"):
        inverse = ca.inv(mass_matrix(q, p))
        bias = ca.mtimes(coriolis_matrix(q, qd, p), qd) + gravity_vector(q, p) + friction_torque(qd, p)
        drift = ca.vertcat(qd, -ca.mtimes(inverse, bias))
        return drift, ca.vertcat(type(x).zeros(2, 2), inverse), q
