"""Symbolic tools for exact feedback linearization (Sec. 2.2).

Lie derivatives, (vector) relative degree, the decoupling matrix and the
linearizing tracking controller of eq. (8)-(9), on CasADi SX and MX.
"""

from .feedback_linearization import linearizing_controller, tracking_coefficients
from .lie import (
    check_nonsingular,
    decoupling_matrix,
    decoupling_matrix_at,
    lie_derivative,
    relative_degree,
)

__all__ = [
    "check_nonsingular",
    "decoupling_matrix",
    "decoupling_matrix_at",
    "lie_derivative",
    "linearizing_controller",
    "relative_degree",
    "tracking_coefficients",
]
