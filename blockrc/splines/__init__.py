"""Uniform B-splines of the trajectory generator (Sec. 2.1).

Exact basis values, the via-point lag, the FIR of eq. (3)-(4), the exact
cyclic interpolation, and the periodic spline as a scipy BSpline.
"""

from .basis import (
    basis_value,
    knot_values,
    knot_values_exact,
    via_point_lag,
    via_point_weights,
    via_point_weights_exact,
)
from .fir import fir_coefficients, fir_control_points
from .interpolation import circulant_column, cyclic_control_points, periodic_bspline

__all__ = [
    "basis_value",
    "circulant_column",
    "cyclic_control_points",
    "fir_coefficients",
    "fir_control_points",
    "knot_values",
    "knot_values_exact",
    "periodic_bspline",
    "via_point_lag",
    "via_point_weights",
    "via_point_weights_exact",
]
