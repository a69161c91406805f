"""Lie derivatives, relative degree, decoupling matrix (Sec. 2.2).

For the input-affine system ``x' = f(x) + g(x) u``, ``y = h(x)`` (eq. 5-6),
with ``g`` an ``n x m`` matrix whose columns are the fields ``g_j``:

* ``L_f h = (dh/dx) f`` and ``L_f^k h = L_f (L_f^(k-1) h)``;
* output ``i`` has relative degree ``r_i`` at ``x0`` when
  ``L_g L_f^k h_i = 0`` near ``x0`` for ``k < r_i - 1`` and
  ``L_g L_f^(r_i - 1) h_i(x0) != 0``;
* for ``m`` outputs (square systems) the vector relative degree also
  requires the decoupling matrix ``Q`` (paper, remark after eq. 10), with
  rows ``L_g L_f^(r_i - 1) h_i``, to be nonsingular at ``x0``.

All functions work on CasADi ``SX`` and ``MX`` expressions of one state ``x``.
"""

from __future__ import annotations

from typing import Any, Optional, Sequence

import casadi as ca
import numpy as np

from ..errors import ParameterError, SymbolicError
from ._expressions import Symbolic, as_expression, check_point, check_state, check_system, evaluate

_NEIGHBOURHOOD_SAMPLES = 5


def lie_derivative(h: Any, f: Any, x: Symbolic, order: int = 1) -> Symbolic:
    """Lie derivative ``L_f^k h`` of a scalar or vector function.

    Parameters
    ----------
    h : casadi.SX or casadi.MX
        Function of ``x``, scalar or column of ``p`` entries.
    f : casadi.SX or casadi.MX
        Vector field, ``n x 1``; for ``order = 1`` it may also be an ``n x m``
        matrix of fields (e.g. ``g``), giving the ``p x m`` matrix ``L_g h``.
    x : casadi.SX or casadi.MX
        State symbols, ``n x 1``.
    order : int, optional
        ``k >= 0``; 0 returns ``h``. Default 1.

    Returns
    -------
    casadi.SX or casadi.MX
        ``L_f^k h = (d L_f^(k-1) h / dx) f``, of the type of ``x``.
    """
    x = check_state(x)
    h = as_expression(h, x, "h")
    f = as_expression(f, x, "f")
    if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or order < 0:
        raise ParameterError("order must be an integer >= 0", parameter="order", found=repr(order))
    if f.size1() != x.numel() or (order > 1 and f.size2() != 1):
        raise ParameterError(
            "the vector field does not match the state",
            parameter="f",
            expected=f"{x.numel()} x 1 (or {x.numel()} x m with order 1)",
            found=f"{f.size1()} x {f.size2()}",
        )
    if not h.is_column():
        raise ParameterError("h must be a scalar or a column", parameter="h", found=f"{h.size1()} x {h.size2()}")
    result = h
    for _ in range(int(order)):
        result = ca.mtimes(ca.jacobian(result, x), f)
    return result


def _is_structural_zero(expression: Symbolic) -> bool:
    """True when the expression is zero by construction."""
    return expression.nnz() == 0 or bool(expression.is_zero())


def _vanishes_near(row: Symbolic, x: Symbolic, point: np.ndarray, atol: float) -> bool:
    """True when ``row`` is numerically zero around ``point``."""
    generator = np.random.default_rng(0)
    radius = 1e-3 * (1.0 + float(np.max(np.abs(point))))
    for _ in range(_NEIGHBOURHOOD_SAMPLES):
        sample = point + radius * generator.uniform(-1.0, 1.0, size=point.shape)
        if np.max(np.abs(evaluate(row, x, sample, "L_g L_f^k h_i"))) > atol:
            return False
    return True


def _output_degree(f: Symbolic, g: Symbolic, h_i: Symbolic, x: Symbolic, point: np.ndarray, index: int, atol: float) -> int:
    """Relative degree of one output at ``point``, or raise."""
    n = x.numel()
    phi = h_i
    for k in range(n):
        row = lie_derivative(phi, g, x)
        if not _is_structural_zero(row):
            value = evaluate(row, x, point, f"L_g L_f^{k} h_{index}")
            if np.max(np.abs(value)) > atol:
                return k + 1
            if not _vanishes_near(row, x, point, atol):
                raise SymbolicError(
                    "relative degree is not defined at x0",
                    output=index,
                    x0=point.tolist(),
                    order=k + 1,
                    found=f"L_g L_f^{k} h_{index} vanishes at x0 but not in a neighbourhood",
                )
        phi = lie_derivative(phi, f, x)
    raise SymbolicError(
        "output has no relative degree: L_g L_f^k h_i vanishes for every k < n",
        output=index,
        x0=point.tolist(),
        max_order_tried=n,
        hint="the input does not reach this output; check g and h",
    )


def decoupling_matrix(
    f: Any, g: Any, h: Any, x: Symbolic, relative_degrees: Optional[Sequence[int]] = None
) -> Symbolic:
    """Decoupling matrix ``Q(x)``, rows ``L_g L_f^(r_i - 1) h_i``.

    Parameters
    ----------
    f, g, h : casadi.SX or casadi.MX
        Drift ``n x 1``, input matrix ``n x m``, outputs ``m x 1`` (eq. 5-6).
    x : casadi.SX or casadi.MX
        State symbols, ``n x 1``.
    relative_degrees : sequence of int, optional
        ``(r_1, ..., r_m)``, e.g. from :func:`relative_degree`. By default the
        structural degrees: for each output the first ``k`` at which
        ``L_g L_f^(k-1) h_i`` is not zero by construction.

    Returns
    -------
    casadi.SX or casadi.MX
        ``Q(x)``, ``m x m`` (paper, remark after eq. 10); for one output the
        scalar ``L_g L_f^(r - 1) h`` of eq. (8).
    """
    f, g, h, x = check_system(f, g, h, x)
    n, m = x.numel(), h.numel()
    degrees = _checked_degrees(relative_degrees, m, n) if relative_degrees is not None else None
    rows = []
    for i in range(m):
        phi = h[i]
        for k in range(n):
            row = lie_derivative(phi, g, x)
            if degrees is None and not _is_structural_zero(row):
                break
            if degrees is not None and k == degrees[i] - 1:
                break
            phi = lie_derivative(phi, f, x)
        else:
            raise SymbolicError(
                "output has no structural relative degree", output=i, max_order_tried=n
            )
        rows.append(row)
    return ca.vertcat(*rows)


def _checked_degrees(relative_degrees: Sequence[int], m: int, n: int) -> tuple[int, ...]:
    """Validate a vector relative degree."""
    degrees = tuple(int(r) for r in relative_degrees)
    if len(degrees) != m or any(r < 1 or r > n for r in degrees):
        raise ParameterError(
            "invalid relative degrees",
            parameter="relative_degrees",
            expected=f"{m} integers in 1..{n}",
            found=list(relative_degrees),
        )
    return degrees


def check_nonsingular(matrix: np.ndarray, x0: np.ndarray, rcond: float = 1e-12) -> np.ndarray:
    """Raise a SymbolicError when the decoupling matrix is singular.

    Parameters
    ----------
    matrix : numpy.ndarray
        ``Q(x0)``, ``m x m``.
    x0 : numpy.ndarray
        The point, for the error message.
    rcond : float, optional
        Singular when the condition number exceeds ``1 / rcond``.

    Returns
    -------
    numpy.ndarray
        ``matrix`` unchanged.
    """
    condition = float(np.linalg.cond(matrix)) if np.all(np.isfinite(matrix)) else float("inf")
    if not np.isfinite(condition) or condition > 1.0 / rcond:
        raise SymbolicError(
            "decoupling matrix is singular at x0: the system cannot be linearized there",
            x0=np.asarray(x0).tolist(),
            determinant=float(np.linalg.det(matrix)) if np.all(np.isfinite(matrix)) else float("nan"),
            condition_number=condition,
            found=np.asarray(matrix).tolist(),
        )
    return matrix


def decoupling_matrix_at(
    f: Any,
    g: Any,
    h: Any,
    x: Symbolic,
    x0: Any,
    relative_degrees: Optional[Sequence[int]] = None,
    rcond: float = 1e-12,
) -> np.ndarray:
    """Value of the decoupling matrix at ``x0``, checked nonsingular.

    Parameters
    ----------
    f, g, h, x : casadi.SX or casadi.MX
        The system, as for :func:`decoupling_matrix`.
    x0 : array_like
        The point, ``n`` numbers.
    relative_degrees : sequence of int, optional
        As for :func:`decoupling_matrix`.
    rcond : float, optional
        Singular when ``cond(Q(x0)) > 1 / rcond``. Default ``1e-12``.

    Returns
    -------
    numpy.ndarray
        ``Q(x0)``, ``m x m``. A SymbolicError giving the determinant and the
        condition number is raised when it is singular.
    """
    expression = decoupling_matrix(f, g, h, x, relative_degrees)
    point = check_point(x0, x)
    return check_nonsingular(evaluate(expression, x, point, "the decoupling matrix"), point, rcond)


def relative_degree(
    f: Any, g: Any, h: Any, x: Symbolic, x0: Any, atol: float = 1e-10
) -> tuple[int, ...]:
    """Relative degree (SISO) or vector relative degree (square MIMO).

    Parameters
    ----------
    f, g, h : casadi.SX or casadi.MX
        Drift ``n x 1``, input matrix ``n x m`` (columns ``g_j``), outputs
        ``m x 1`` (eq. 5-6 and the MIMO remark).
    x : casadi.SX or casadi.MX
        State symbols, ``n x 1``.
    x0 : array_like
        The point, ``n`` numbers.
    atol : float, optional
        A Lie derivative is zero at a point when all its entries are at most
        ``atol`` in magnitude. Default ``1e-10``.

    Returns
    -------
    tuple of int
        ``(r_1, ..., r_m)``; ``(r,)`` for one output.

    Raises
    ------
    SymbolicError
        Naming the output, ``x0`` and the order, when ``L_g L_f^k h_i``
        vanishes at ``x0`` but not near it, or for every ``k < n``; or, for
        ``m > 1``, when the decoupling matrix is singular at ``x0``.

    Notes
    -----
    "Zero near ``x0``" is decided structurally (zero by construction) or, for
    an expression that is not, by evaluation at 5 seeded points within
    ``1e-3 (1 + |x0|)`` of ``x0``.
    """
    f, g, h, x = check_system(f, g, h, x)
    point = check_point(x0, x)
    degrees = tuple(_output_degree(f, g, h[i], x, point, i, atol) for i in range(h.numel()))
    if h.numel() > 1:
        decoupling_matrix_at(f, g, h, x, point, degrees)
    return degrees
