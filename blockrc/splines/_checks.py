"""Input validation shared by the spline modules."""

from __future__ import annotations

import numbers
from typing import Any

import numpy as np

from ..errors import ParameterError


def check_int(value: Any, parameter: str, minimum: int) -> int:
    """Return ``value`` as an int, or raise a ParameterError.

    Parameters
    ----------
    value : Any
        The candidate integer (bool is refused).
    parameter : str
        Name of the parameter, for the error message.
    minimum : int
        Smallest accepted value.

    Returns
    -------
    int
        ``value`` converted to a Python int.
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ParameterError(
            f"{parameter} must be an integer",
            parameter=parameter,
            expected=f"int >= {minimum}",
            found=repr(value),
        )
    if value < minimum:
        raise ParameterError(
            f"{parameter} is too small",
            parameter=parameter,
            expected=f"int >= {minimum}",
            found=int(value),
        )
    return int(value)


def check_positive(value: Any, parameter: str) -> float:
    """Return ``value`` as a finite positive float.

    Parameters
    ----------
    value : Any
        The candidate number.
    parameter : str
        Name of the parameter, for the error message.

    Returns
    -------
    float
        ``value`` converted to float.
    """
    try:
        number = float(value)
    except (TypeError, ValueError) as exc:
        raise ParameterError(
            f"{parameter} must be a number", parameter=parameter, expected="float > 0", found=repr(value)
        ) from exc
    if not np.isfinite(number) or number <= 0.0:
        raise ParameterError(
            f"{parameter} must be finite and positive", parameter=parameter, expected="float > 0", found=number
        )
    return number


def check_points(values: Any, parameter: str) -> np.ndarray:
    """Return cyclic points as a finite float array (1-D or 2-D).

    Parameters
    ----------
    values : array_like
        Shape ``(N,)`` (one channel) or ``(m, N)`` (``m`` channels, ``N`` points).
    parameter : str
        Name of the parameter, for the error message.

    Returns
    -------
    numpy.ndarray
        The values as float64, same shape, ``N >= 1``.
    """
    try:
        array = np.array(values, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ParameterError(
            f"{parameter} must be numeric", parameter=parameter, expected="array of shape (m, N) or (N,)"
        ) from exc
    if array.ndim not in (1, 2) or array.shape[-1] == 0:
        raise ParameterError(
            f"{parameter} has the wrong shape",
            parameter=parameter,
            expected="(m, N) or (N,) with N >= 1",
            found=f"shape {array.shape}",
        )
    if not np.all(np.isfinite(array)):
        raise ParameterError(f"{parameter} must be finite", parameter=parameter, found="NaN or infinity")
    return array
