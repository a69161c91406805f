"""Inverse-dynamics control of the arm (paper eq. 15-17).

``tau = Mh(q) v + Ch(q, qd) qd + gh(q)`` (eq. 15) with the controller's
model (hats: :meth:`~blockrc.robots.parameters.ArmParameters.with_uncertainty`,
no friction) linearizes the arm to ``qdd = v``; the laws (16) and (17) put
every root of the error dynamics at -8 with the case file's gains.
"""

from __future__ import annotations

from typing import Any

import casadi as ca

from .parameters import ArmParameterLike
from ._signals import as_pair, casadi_errors
from .two_link_arm import coriolis_matrix, gravity_vector, mass_matrix

PD_KP = 64.0
PD_KV = 16.0
PID_KP = 192.0
PID_KV = 24.0
PID_KI = 512.0


def inverse_dynamics_torque(q: Any, qd: Any, v: Any, p_hat: ArmParameterLike) -> Any:
    """Computed torque of eq. (15), without friction.

    Parameters
    ----------
    q : casadi expression or array_like
        Joint angles [rad], 2 entries.
    qd : casadi expression or array_like
        Joint velocities [rad/s], 2 entries.
    v : casadi expression or array_like
        Auxiliary input, the commanded acceleration [rad/s^2], 2 entries.
    p_hat : ArmParameters or ArmSymbols
        The controller's model; its friction ``d`` is ignored.

    Returns
    -------
    casadi.SX, casadi.MX or casadi.DM
        ``tau = Mh(q) v + Ch(q, qd) qd + gh(q)`` [N m], 2 x 1.
    """
    v, qd_col = as_pair(v, "v"), as_pair(qd, "qd")
    with casadi_errors("inverse_dynamics_torque"):
        return (
            ca.mtimes(mass_matrix(q, p_hat), v)
            + ca.mtimes(coriolis_matrix(q, qd, p_hat), qd_col)
            + gravity_vector(q, p_hat)
        )


def pd_law(
    q: Any, qd: Any, q_ref: Any, qd_ref: Any, qdd_ref: Any, kp: float = PD_KP, kv: float = PD_KV
) -> Any:
    """Auxiliary input of the PD law, eq. (16).

    Parameters
    ----------
    q, qd : casadi expression or array_like
        Joint angles [rad] and velocities [rad/s], 2 entries each.
    q_ref, qd_ref, qdd_ref : casadi expression or array_like
        Reference ``q*``, ``qd*``, ``qdd*``, 2 entries each.
    kp : float, optional
        ``KP`` [1/s^2], the same on both joints. Default 64.
    kv : float, optional
        ``KV`` [1/s]. Default 16 (with 64: double root at -8).

    Returns
    -------
    casadi.SX, casadi.MX or casadi.DM
        ``v = qdd* + KV (qd* - qd) + KP (q* - q)`` [rad/s^2], 2 x 1.
    """
    q, qd = as_pair(q, "q"), as_pair(qd, "qd")
    q_ref, qd_ref, qdd_ref = as_pair(q_ref, "q_ref"), as_pair(qd_ref, "qd_ref"), as_pair(qdd_ref, "qdd_ref")
    with casadi_errors("pd_law"):
        return qdd_ref + kv * (qd_ref - qd) + kp * (q_ref - q)


def pid_law(
    q: Any,
    qd: Any,
    q_ref: Any,
    qd_ref: Any,
    qdd_ref: Any,
    error_integral: Any,
    kp: float = PID_KP,
    kv: float = PID_KV,
    ki: float = PID_KI,
) -> Any:
    """Auxiliary input of the PID law, eq. (17).

    Parameters
    ----------
    q, qd : casadi expression or array_like
        Joint angles [rad] and velocities [rad/s], 2 entries each.
    q_ref, qd_ref, qdd_ref : casadi expression or array_like
        Reference ``q*``, ``qd*``, ``qdd*``, 2 entries each.
    error_integral : casadi expression or array_like
        ``integral (q* - q) dt`` [rad s], a state of the caller whose
        derivative is ``q* - q``.
    kp : float, optional
        ``KP`` [1/s^2]. Default 192.
    kv : float, optional
        ``KV`` [1/s]. Default 24.
    ki : float, optional
        ``KI`` [1/s^3]. Default 512 (triple root at -8).

    Returns
    -------
    casadi.SX, casadi.MX or casadi.DM
        ``v = qdd* + KV (qd* - qd) + KP (q* - q) + KI integral`` [rad/s^2].
    """
    integral = as_pair(error_integral, "error_integral")
    pd = pd_law(q, qd, q_ref, qd_ref, qdd_ref, kp, kv)
    with casadi_errors("pid_law"):
        return pd + ki * integral
