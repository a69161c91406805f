"""The paper's two-link planar arm (Sec. 4) and its controllers.

Parameters (numeric or symbolic), the CasADi builders of eq. (14), the
input-affine form used by :mod:`blockrc.symbolic`, and the inverse-dynamics
laws (15)-(17). The defaults are the paper's Table 1 (:data:`TABLE1_PLANT`);
the paper's case file is read by :func:`blockrc.paper.case.load_case`.
"""

from typing import Any

from ..deprecation import moved_attribute
from .inverse_dynamics import (
    PD_KP,
    PD_KV,
    PID_KI,
    PID_KP,
    PID_KV,
    inverse_dynamics_torque,
    pd_law,
    pid_law,
)
from .parameters import PARAMETER_NAMES, TABLE1_PLANT, ArmParameters, ArmSymbols, uncertainty_draw
from .two_link_arm import (
    coriolis_matrix,
    forward_dynamics,
    friction_torque,
    gravity_vector,
    input_affine_form,
    kinetic_energy,
    mass_matrix,
    potential_energy,
)

__all__ = [
    "PARAMETER_NAMES",
    "PD_KP",
    "PD_KV",
    "PID_KI",
    "PID_KP",
    "PID_KV",
    "TABLE1_PLANT",
    "ArmParameters",
    "ArmSymbols",
    "coriolis_matrix",
    "forward_dynamics",
    "friction_torque",
    "gravity_vector",
    "input_affine_form",
    "inverse_dynamics_torque",
    "kinetic_energy",
    "mass_matrix",
    "pd_law",
    "pid_law",
    "potential_energy",
    "uncertainty_draw",
]

#: Names that moved to the paper's package (kept one release, with a warning).
_MOVED = {"load_case": "blockrc.paper.case:load_case"}


def __getattr__(name: str) -> Any:
    return moved_attribute(__name__, name, _MOVED)
