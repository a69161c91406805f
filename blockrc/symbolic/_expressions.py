"""Shared checks and numeric evaluation of CasADi expressions."""

from __future__ import annotations

from typing import Any, Union

import casadi as ca
import numpy as np

from ..errors import ParameterError, SymbolicError

Symbolic = Union[ca.SX, ca.MX]


def check_state(x: Any) -> Symbolic:
    """Check that ``x`` is a column of pure CasADi symbols.

    Parameters
    ----------
    x : casadi.SX or casadi.MX
        The state vector, e.g. ``casadi.SX.sym("x", n)``.

    Returns
    -------
    casadi.SX or casadi.MX
        ``x`` itself.
    """
    if not isinstance(x, (ca.SX, ca.MX)):
        raise SymbolicError(
            "the state must be a CasADi symbol", parameter="x", expected="casadi.SX or casadi.MX", found=type(x).__name__
        )
    if not x.is_column() or not x.is_valid_input():
        raise SymbolicError(
            "the state must be a column of pure symbols",
            parameter="x",
            expected="e.g. casadi.SX.sym('x', n)",
            found=f"{type(x).__name__} of shape {x.shape}",
        )
    return x


def as_expression(value: Any, x: Symbolic, parameter: str) -> Symbolic:
    """Return ``value`` as an expression of the same type as ``x``.

    Parameters
    ----------
    value : casadi.SX, casadi.MX, casadi.DM or array_like
        The expression; numbers and arrays become constants.
    x : casadi.SX or casadi.MX
        The state, whose type the result takes.
    parameter : str
        Name of the argument, for the error message.

    Returns
    -------
    casadi.SX or casadi.MX
        The expression, of ``type(x)``.
    """
    kind = type(x)
    if isinstance(value, kind):
        return value
    if isinstance(value, (ca.SX, ca.MX)):
        raise SymbolicError(
            f"{parameter} and x are different CasADi types",
            parameter=parameter,
            expected=kind.__name__,
            found=type(value).__name__,
        )
    try:
        return kind(ca.DM(np.asarray(value, dtype=float)))
    except (TypeError, ValueError, NotImplementedError, RuntimeError) as exc:
        raise ParameterError(
            f"{parameter} is neither a CasADi expression nor numeric",
            parameter=parameter,
            found=type(value).__name__,
        ) from exc


def check_point(x0: Any, x: Symbolic) -> np.ndarray:
    """Return the point ``x0`` as a float vector matching ``x``.

    Parameters
    ----------
    x0 : array_like
        The point, ``n`` numbers.
    x : casadi.SX or casadi.MX
        The state vector (``n`` entries).

    Returns
    -------
    numpy.ndarray
        Shape ``(n,)``.
    """
    try:
        point = np.asarray(x0, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise ParameterError("x0 must be numeric", parameter="x0", found=repr(x0)) from exc
    if point.size != x.numel() or not np.all(np.isfinite(point)):
        raise ParameterError(
            "x0 does not match the state",
            parameter="x0",
            expected=f"{x.numel()} finite numbers",
            found=point.tolist(),
        )
    return point


def evaluate(expression: Symbolic, x: Symbolic, point: np.ndarray, what: str) -> np.ndarray:
    """Evaluate an expression of ``x`` at a numeric point.

    Parameters
    ----------
    expression : casadi.SX or casadi.MX
        Expression depending on ``x`` only.
    x : casadi.SX or casadi.MX
        The state.
    point : numpy.ndarray
        Value of ``x``.
    what : str
        Description of the expression, for the error message.

    Returns
    -------
    numpy.ndarray
        The value, 2-D, of the expression's shape.
    """
    try:
        function = ca.Function("evaluate", [x], [expression])
        return np.array(function(point), dtype=float).reshape(expression.shape)
    except RuntimeError as exc:
        raise SymbolicError(
            f"cannot evaluate {what} at x0",
            expression=what,
            hint="the expression must depend on x only (no free parameter symbols)",
        ) from exc


def check_system(f: Any, g: Any, h: Any, x: Any) -> tuple[Symbolic, Symbolic, Symbolic, Symbolic]:
    """Check the shapes of a square input-affine system.

    Parameters
    ----------
    f, g, h : casadi.SX, casadi.MX or array_like
        Drift ``n x 1``, input matrix ``n x m``, outputs ``m x 1``.
    x : casadi.SX or casadi.MX
        State symbols, ``n x 1``.

    Returns
    -------
    tuple
        ``(f, g, h, x)`` as expressions of the type of ``x``.
    """
    x = check_state(x)
    f, g, h = (as_expression(v, x, name) for v, name in ((f, "f"), (g, "g"), (h, "h")))
    n = x.numel()
    if f.shape != (n, 1):
        raise ParameterError("f must be an n x 1 field", parameter="f", expected=f"{n} x 1", found=f.shape)
    if g.size1() != n:
        raise ParameterError("g must have n rows", parameter="g", expected=f"{n} x m", found=g.shape)
    if not h.is_column() or h.numel() != g.size2():
        raise ParameterError(
            "the system must be square: one output per input",
            parameter="h",
            expected=f"{g.size2()} outputs (g has {g.size2()} columns)",
            found=f"h of shape {h.shape}",
        )
    return f, g, h, x
