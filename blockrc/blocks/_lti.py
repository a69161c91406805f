"""Shared helpers of the linear blocks: matrices, python-control systems, periods.

python-control encodes the time base in ``dt``: ``0`` continuous, a positive
float the sample period, ``True`` discrete with an unspecified period and
``None`` unspecified. The helpers here read that once and turn it into the
named choices of blockrc (a continuous block, or a periodic one with an exact
period).
"""

from __future__ import annotations

import math
from typing import Any, Optional

import casadi as ca
import numpy as np

from ..errors import ParameterError
from ..framework.sample_time import TimeLike, to_fraction
from ..framework.checks import check_matrix_shape, real_array

Matrices = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]


def _matrix(value: Any, block: str, parameter: str, vector_as: str) -> np.ndarray:
    """A 2-D array; a 1-D vector is read as a ``vector_as`` ("row" or "column")."""
    arr = real_array(value, block, parameter)
    if arr.ndim == 0:
        return arr.reshape(1, 1)
    if arr.ndim == 1:
        return arr.reshape(1, -1) if vector_as == "row" else arr.reshape(-1, 1)
    if arr.ndim > 2:
        raise ParameterError(
            f"{parameter} must be a matrix", block=block, parameter=parameter, found=f"shape {arr.shape}"
        )
    return arr


def state_space_matrices(A: Any, B: Any, C: Any, D: Any, block: str) -> Matrices:
    """Validate ``A, B, C, D`` (``D`` may be None: zero) and return 2-D float arrays.

    A 1-D ``B`` is a column, a 1-D ``C`` a row, scalars are 1 x 1.
    """
    a = _matrix(A, block, "A", "row")
    if a.size == 0:
        a = np.zeros((0, 0))
    if a.shape[0] != a.shape[1]:
        raise ParameterError("A must be square", block=block, parameter="A", found=f"shape {a.shape}")
    n = a.shape[0]
    if n == 0:
        if D is None:
            raise ParameterError("a system without states needs D", block=block, parameter="D", found=None)
        d = _matrix(D, block, "D", "row")
        for value, parameter in ((B, "B"), (C, "C")):
            if real_array(value, block, parameter).size:
                raise ParameterError(
                    f"{parameter} must be empty when A is", block=block, parameter=parameter, found=np.shape(value)
                )
        b, c = np.zeros((0, d.shape[1])), np.zeros((d.shape[0], 0))
    else:
        b, c, d = _input_output_matrices(n, B, C, D, block)
    if b.shape[1] == 0 or c.shape[0] == 0:
        raise ParameterError(
            "the system needs at least one input and one output", block=block, parameter="B, C",
            found=f"{b.shape[1]} inputs, {c.shape[0]} outputs",
        )
    return a, b, c, d


def _input_output_matrices(n: int, B: Any, C: Any, D: Any, block: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``B, C, D`` of a system with ``n >= 1`` states; a scalar ``D`` is broadcast."""
    b = _matrix(B, block, "B", "column")
    c = _matrix(C, block, "C", "row")
    if b.shape[0] != n:
        raise ParameterError(
            "B must have as many rows as A", block=block, parameter="B",
            expected=f"{n} rows", found=f"shape {b.shape}",
        )
    if c.shape[1] != n:
        raise ParameterError(
            "C must have as many columns as A", block=block, parameter="C",
            expected=f"{n} columns", found=f"shape {c.shape}",
        )
    shape = (c.shape[0], b.shape[1])
    if D is None:
        d = np.zeros(shape)
    elif real_array(D, block, "D").ndim == 0:
        d = np.full(shape, float(real_array(D, block, "D")))
    else:
        d = _matrix(D, block, "D", "row")
    check_matrix_shape(d, shape, block, "D")
    return b, c, d


def control_state_space(system: Any, block: str) -> tuple[Matrices, Any]:
    """``(A, B, C, D), dt`` of a ``control.StateSpace``."""
    matrices = state_space_matrices(system.A, system.B, system.C, system.D, block)
    return matrices, system.dt


def is_control_system(value: Any, kind: str) -> bool:
    """Whether ``value`` is a python-control ``StateSpace`` or ``TransferFunction``."""
    try:
        import control
    except ImportError:  # pragma: no cover - control is a dependency
        return False
    return isinstance(value, getattr(control, kind))


def require_continuous(dt: Any, block: str, hint: str) -> None:
    """Raise unless a python-control ``dt`` denotes continuous time (0 or None)."""
    if dt is None or (not isinstance(dt, bool) and dt == 0):
        return
    raise ParameterError(
        "the system is discrete-time; this block is continuous", block=block, parameter="dt",
        expected="dt == 0", found=f"dt = {dt!r}", hint=hint,
    )


def discrete_period(dt: Any, period_s: Optional[TimeLike], block: str, hint: str) -> TimeLike:
    """The sample period of a discrete block from a system's ``dt`` and/or ``period_s``.

    Parameters
    ----------
    dt : None, True, 0 or float
        ``dt`` of a python-control system, or None when none was given.
    period_s : float, optional
        The period asked for; must agree with a numeric ``dt``.
    """
    if dt is not None and not isinstance(dt, bool) and dt == 0:
        raise ParameterError(
            "the system is continuous-time; this block is discrete", block=block, parameter="dt",
            expected="dt > 0 (or True with period_s)", found="dt = 0", hint=hint,
        )
    if dt is None or dt is True:
        if period_s is None:
            raise ParameterError(
                "the sample period is not known", block=block, parameter="period_s",
                expected="period_s, or a system with a numeric dt", found=f"dt = {dt!r}, period_s = None",
            )
        return period_s
    dt_value = float(dt)
    if period_s is None:
        return dt_value
    if to_fraction(period_s, "period") != to_fraction(dt_value, "dt") and not math.isclose(
        float(to_fraction(period_s, "period")), dt_value, rel_tol=1e-12, abs_tol=0.0
    ):
        raise ParameterError(
            "period_s differs from the system's sample time dt", block=block, parameter="period_s",
            expected=f"period_s = dt = {dt_value!r} (or leave period_s out)", found=f"period_s = {period_s!r}",
            hint="discretise the system for this period (control.c2d) or drop period_s",
        )
    return period_s


def has_feedthrough(d: np.ndarray) -> bool:
    """Whether a feedthrough matrix has a nonzero entry."""
    return bool(np.any(d != 0))


def shift_in(buffer: Any, value: Any, width: int) -> Any:
    """A FIFO buffer (oldest first, ``width`` values per slot) with ``value`` appended."""
    n = buffer.shape[0]
    if n == width:
        return value
    return ca.vertcat(buffer[width:n], value)


def initial_state(x0: Any, n: int, block: str) -> np.ndarray:
    """An initial state of ``n`` values (a scalar is broadcast), or raise."""
    arr = real_array(0.0 if x0 is None else x0, block, "x0")
    if arr.ndim == 0:
        return np.full(n, float(arr))
    arr = arr.reshape(-1) if arr.ndim == 2 and 1 in arr.shape else arr
    if arr.ndim != 1 or arr.size != n:
        raise ParameterError(
            "x0 has the wrong size", block=block, parameter="x0", expected=f"{n} values", found=f"shape {arr.shape}"
        )
    return arr


def divide_by_leading(num: np.ndarray, den: np.ndarray, block: str) -> tuple[np.ndarray, np.ndarray]:
    """``(num / den[0], den / den[0])``, or a ParameterError if that overflows (a tiny ``den[0]``)."""
    with np.errstate(over="ignore", invalid="ignore"):
        b, a = num / den[0], den / den[0]
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        raise ParameterError(
            "the coefficients overflow when divided by the leading coefficient of den", block=block,
            parameter="num, den", expected="a leading coefficient of den that is not tiny", found=f"den[0] = {den[0]!r}",
        )
    return b, a


def polynomial(value: Any, block: str, parameter: str) -> np.ndarray:
    """Coefficients of a polynomial (highest power first), leading zeros removed."""
    arr = real_array(value, block, parameter)
    if arr.ndim > 1:
        raise ParameterError(
            f"{parameter} must be a coefficient vector", block=block, parameter=parameter, found=f"shape {arr.shape}"
        )
    arr = np.trim_zeros(arr.reshape(-1), "f")
    if arr.size == 0:
        raise ParameterError(f"{parameter} must not be zero", block=block, parameter=parameter, found=value)
    return arr


def siso_coefficients(system: Any, block: str) -> tuple[np.ndarray, np.ndarray]:
    """``num, den`` of a SISO ``control.TransferFunction``."""
    if system.ninputs != 1 or system.noutputs != 1:
        raise ParameterError(
            "only single-input single-output transfer functions are supported", block=block,
            expected="1 input, 1 output", found=f"{system.ninputs} inputs, {system.noutputs} outputs",
            hint="convert a MIMO system with control.ss() and use a StateSpace block",
        )
    return np.asarray(system.num[0][0], dtype=float), np.asarray(system.den[0][0], dtype=float)


def controllable_canonical(num: Any, den: Any, block: str) -> Matrices:
    """State-space realisation of a proper ``num(s) / den(s)`` (controllable canonical form).

    With ``den = s^n + a_1 s^(n-1) + ... + a_n`` (after division by its leading
    coefficient) and ``num = b_0 s^n + ... + b_n``: ``A`` is the companion matrix
    with first row ``-a``, ``B = e_1``, ``C_i = b_i - a_i b_0`` and ``D = b_0``
    (the form of ``scipy.signal.tf2ss``).
    """
    b = polynomial(num, block, "num")
    a = polynomial(den, block, "den")
    n = a.size - 1
    if b.size - 1 > n:
        raise ParameterError(
            "the transfer function is improper (numerator degree above denominator degree)", block=block,
            parameter="num", expected=f"degree <= {n}", found=f"degree {b.size - 1}",
            hint="an improper transfer function differentiates its input; add poles to make it proper",
        )
    b, a = divide_by_leading(np.concatenate((np.zeros(n + 1 - b.size), b)), a, block)
    d = np.array([[b[0]]])
    if n == 0:
        return np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), d
    A = np.zeros((n, n))
    A[0, :] = -a[1:]
    A[1:, :-1] = np.eye(n - 1)
    B = np.zeros((n, 1))
    B[0, 0] = 1.0
    C = (b[1:] - a[1:] * b[0]).reshape(1, n)
    return A, B, C, d
