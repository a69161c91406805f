"""The arm and its inverse-dynamics controller as blocks (paper Fig. 4)."""

from __future__ import annotations

from typing import Any, Optional

import casadi as ca
import numpy as np

from ..errors import ParameterError
from ..framework.block import LeafBlock
from ..framework.quantities import Quantities, Quantity, StatePart
from .inverse_dynamics import PD_KP, PD_KV, PID_KI, PID_KP, PID_KV, inverse_dynamics_torque, pd_law, pid_law
from .parameters import PARAMETER_NAMES, ArmParameters, ArmSymbols
from .two_link_arm import forward_dynamics

#: Parameter units, for reports and the FMI model description.
PARAMETER_UNITS = {"J": "kg.m2", "d": "N.m.s/rad", "m": "kg", "lc": "m", "l": "m", "g0": "m/s2"}
_PARAMETER_WORDS = {"J": "link inertias about the centres of mass", "d": "viscous joint friction",
                    "m": "link masses", "lc": "distances of the centres of mass from the joints",
                    "l": "link lengths", "g0": "gravitational acceleration"}
#: Physical parameters of the arm: all but gravity are non-negative.
ARM_PARAMETER_QUANTITIES = {
    name: Quantity(unit, min=None if name == "g0" else 0.0, description=_PARAMETER_WORDS[name])
    for name, unit in PARAMETER_UNITS.items()
}
#: The arm's joint signals.
JOINT_QUANTITIES = {
    "q": Quantity("rad", description="joint angles"),
    "qd": Quantity("rad/s", description="joint velocities"),
    "qdd": Quantity("rad/s2", description="joint accelerations"),
    "tau": Quantity("N.m", description="joint torques"),
}


def _declare_arm_parameters(block: LeafBlock, params: ArmParameters) -> None:
    for name in ("J", "d", "m", "lc", "l"):
        block.declare_parameter(name, np.array(getattr(params, name), dtype=float))
    block.declare_parameter("g0", float(params.g0))


def _symbols(p: dict[str, Any]) -> ArmSymbols:
    vector = ca.vertcat(p["J"], p["d"], p["m"], p["lc"], p["l"], p["g0"])
    return ArmSymbols.from_vector(vector)


class TwoLinkArm(LeafBlock):
    """The two-link planar arm in a vertical plane (paper eq. 14, with friction).

    Ports
    -----
    tau : input, width 2 -- joint torques [N m]
    q : output, width 2 -- joint angles [rad] (no feedthrough)
    qd : output, width 2 -- joint velocities [rad/s] (no feedthrough)

    Equations
    ---------
    M(q) qdd + C(q, qd) qd + g(q) + D qd = tau  (eq. 14 plus viscous friction D)

    Timing: continuous; state x = (q1, q2, qd1, qd2).

    Parameters
    ----------
    name : str
        Block name.
    params : ArmParameters, optional
        Physical parameters (default: the paper's Table 1, :meth:`ArmParameters.table1`); tunable per context
        as ``J, d, m, lc, l`` (pairs) and ``g0``.
    q0, qd0 : array_like
        Initial joint angles and velocities.
    """

    def __init__(self, name: str, params: Optional[ArmParameters] = None, q0: Any = (0.0, 0.0), qd0: Any = (0.0, 0.0)) -> None:
        super().__init__(name)
        params = params or ArmParameters.table1()
        x0 = np.concatenate([np.asarray(q0, float).reshape(-1), np.asarray(qd0, float).reshape(-1)])
        if x0.size != 4:
            raise ParameterError("q0 and qd0 need two entries each", block=name, found=x0.size)
        _declare_arm_parameters(self, params)
        self.declare_input("tau", 2, unit="N.m")
        self.declare_continuous_state(x0, self._derivative_cb)
        self.declare_output("q", lambda t, x, u, p: x.continuous[0:2], width=2, depends_on=(), unit="rad")
        self.declare_output("qd", lambda t, x, u, p: x.continuous[2:4], width=2, depends_on=(), unit="rad/s")
        self.quantities = Quantities(
            ports={k: JOINT_QUANTITIES[k] for k in ("tau", "q", "qd")},
            parameters=ARM_PARAMETER_QUANTITIES,
            state=(StatePart("q", 2, JOINT_QUANTITIES["q"]), StatePart("qd", 2, JOINT_QUANTITIES["qd"])),
        )

    @staticmethod
    def _derivative_cb(t: Any, x: Any, u: Any, p: Any) -> Any:
        q, qd = x.continuous[0:2], x.continuous[2:4]
        return ca.vertcat(qd, forward_dynamics(q, qd, u[0], _symbols(p)))


class InverseDynamicsController(LeafBlock):
    """Inverse-dynamics (computed-torque) controller with PD or PID law.

    Ports
    -----
    q, qd : inputs, width 2 -- measured joint angles [rad] and velocities [rad/s]
    q_ref, qd_ref, qdd_ref : inputs, width 2 -- reference and its derivatives
    tau : output, width 2 -- joint torques [N m]

    Equations
    ---------
    tau = Mh(q) v + Ch(q, qd) qd + gh(q)                         (eq. 15)
    PD:  v = qdd* + KV (qd* - qd) + KP (q* - q)                    (eq. 16)
    PID: v = PD + KI z,  z' = q* - q                               (eq. 17)

    Timing: continuous (the PID law has the integral state z, starting at 0).

    Parameters
    ----------
    name : str
        Block name.
    model : ArmParameters, optional
        The controller's model of the arm (friction ignored); default nominal.
    law : {"pd", "pid"}
        Tracking law.
    kp, kv, ki : float, optional
        Gains (defaults: the case file's, all roots at -8).
    """

    def __init__(
        self, name: str, model: Optional[ArmParameters] = None, law: str = "pd",
        kp: Optional[float] = None, kv: Optional[float] = None, ki: Optional[float] = None,
    ) -> None:
        super().__init__(name)
        if law not in ("pd", "pid"):
            raise ParameterError("unknown tracking law", block=name, parameter="law", expected="'pd' or 'pid'", found=repr(law))
        model = (model or ArmParameters.table1()).without_friction()
        _declare_arm_parameters(self, model)
        pid = law == "pid"
        self.declare_parameter("KP", kp if kp is not None else (PID_KP if pid else PD_KP))
        self.declare_parameter("KV", kv if kv is not None else (PID_KV if pid else PD_KV))
        for port, unit in (("q", "rad"), ("qd", "rad/s"), ("q_ref", "rad"), ("qd_ref", "rad/s"), ("qdd_ref", "rad/s2")):
            self.declare_input(port, 2, unit=unit)
        if pid:
            self.declare_parameter("KI", ki if ki is not None else PID_KI)
            self.declare_continuous_state([0.0, 0.0], lambda t, x, u, p: u[2] - u[0])
        self.declare_output("tau", self._torque(pid), width=2, unit="N.m")
        joint = JOINT_QUANTITIES
        self.quantities = Quantities(
            ports={"q": joint["q"], "qd": joint["qd"], "tau": joint["tau"],
                   "q_ref": Quantity("rad", description="reference joint angles"),
                   "qd_ref": Quantity("rad/s", description="reference joint velocities"),
                   "qdd_ref": Quantity("rad/s2", description="reference joint accelerations")},
            parameters={**ARM_PARAMETER_QUANTITIES, "KP": Quantity("1/s2", description="position gain"),
                        "KV": Quantity("1/s", description="velocity gain"),
                        "KI": Quantity("1/s3", description="integral gain")},
            state=(StatePart("z", 2, Quantity("rad.s", description="integral of the joint angle error")),)
            if pid else (),
        )

    @staticmethod
    def _torque(pid: bool) -> Any:
        def tau(t: Any, x: Any, u: Any, p: Any) -> Any:
            q, qd, q_ref, qd_ref, qdd_ref = u
            if pid:
                v = pid_law(q, qd, q_ref, qd_ref, qdd_ref, x.continuous, p["KP"], p["KV"], p["KI"])
            else:
                v = pd_law(q, qd, q_ref, qd_ref, qdd_ref, p["KP"], p["KV"])
            return inverse_dynamics_torque(q, qd, v, _symbols(p))

        return tau


__all__ = ["TwoLinkArm", "InverseDynamicsController", "PARAMETER_UNITS", "PARAMETER_NAMES"]
