"""Exact feedback linearization for output tracking (eq. 7-10).

For a square input-affine system with vector relative degree
``(r_1, ..., r_m)`` at ``x0`` the controller is

.. math::

    u = Q(x)^{-1} \\left( v - b(x) \\right), \\qquad
    b_i(x) = L_f^{r_i} h_i(x),

(eq. 8; ``Q`` the decoupling matrix, ``Q = L_g L_f^(n-1) h`` for one
output), with the tracking law (eq. 9)

.. math::

    v_i = y_{r,i}^{(r_i)}
        + \\sum_{k=0}^{r_i - 1} \\alpha_{i,k}
          \\left( y_{r,i}^{(k)} - L_f^k h_i(x) \\right),

which gives each output the error dynamics (eq. 10)
``e_i^(r_i) + alpha_(i, r_i - 1) e_i^(r_i - 1) + ... + alpha_(i, 0) e_i = 0``,
``e_i = y_(r,i) - y_i``, whose roots are the chosen poles.
"""

from __future__ import annotations

import numbers
from typing import Any, Optional, Sequence, Union, cast

import casadi as ca
import numpy as np

from ..errors import ParameterError, SymbolicError
from ._expressions import Symbolic, check_point, check_system
from .lie import decoupling_matrix, lie_derivative, relative_degree

PolesLike = Union[Sequence[complex], Sequence[Sequence[complex]]]


def tracking_coefficients(poles: Sequence[complex]) -> np.ndarray:
    """Coefficients ``alpha_k`` of eq. (9)-(10) from the error poles.

    Parameters
    ----------
    poles : sequence of complex
        The ``r`` roots of ``s^r + alpha_(r-1) s^(r-1) + ... + alpha_0``;
        complex roots must come in conjugate pairs.

    Returns
    -------
    numpy.ndarray
        ``(alpha_0, ..., alpha_(r-1))``, real.

    Examples
    --------
    >>> tracking_coefficients([-8.0, -8.0])
    array([64., 16.])
    """
    roots = np.asarray(poles, dtype=complex).reshape(-1)
    if roots.size == 0 or not np.all(np.isfinite(roots)):
        raise ParameterError("poles must be finite numbers", parameter="poles", found=list(poles))
    polynomial = np.poly(roots)
    if np.iscomplexobj(polynomial):
        raise ParameterError(
            "complex poles must come in conjugate pairs",
            parameter="poles",
            found=roots.tolist(),
        )
    return np.asarray(polynomial[:0:-1], dtype=float)


def _poles_per_output(poles: PolesLike, degrees: Sequence[int]) -> list[np.ndarray]:
    """One coefficient vector per output from flat or nested poles."""
    flat = all(isinstance(p, numbers.Number) for p in poles)
    per_output: list[list[complex]] = (
        [list(cast(Sequence[complex], poles))] * len(degrees) if flat
        else [list(p) for p in cast(Sequence[Sequence[complex]], poles)]
    )
    if len(per_output) != len(degrees) or any(len(p) != r for p, r in zip(per_output, degrees)):
        raise ParameterError(
            "the number of poles must equal each output's relative degree",
            parameter="poles",
            expected=f"relative degrees {list(degrees)}: {sum(degrees) if not flat else degrees[0]} poles"
            + ("" if flat else " in per-output lists"),
            found=list(poles),
        )
    return [tracking_coefficients(p) for p in per_output]


def linearizing_controller(
    f: Any,
    g: Any,
    h: Any,
    x: Symbolic,
    poles: PolesLike,
    x0: Optional[Any] = None,
    name: str = "fl_controller",
) -> ca.Function:
    """The linearizing tracking controller of eq. (8)-(9).

    Parameters
    ----------
    f, g, h : casadi.SX or casadi.MX
        Drift ``n x 1``, input matrix ``n x m``, outputs ``m x 1``.
    x : casadi.SX or casadi.MX
        State symbols, ``n x 1``.
    poles : sequence of complex, or sequence of sequences
        Roots of the error dynamics (eq. 10): one list of ``r`` roots used
        for every output (all outputs of relative degree ``r``), e.g.
        ``[-8, -8]``, or one list per output.
    x0 : array_like, optional
        Point at which the relative degrees are determined and the
        decoupling matrix is checked nonsingular. Default: the origin.
    name : str, optional
        Name of the Function. Default ``"fl_controller"``.

    Returns
    -------
    casadi.Function
        ``u = name(x, yref_derivs)``. Input ``x`` (``n``); input
        ``yref_derivs`` of length ``sum_i (r_i + 1)``, for each output in
        turn its reference and derivatives ``y_ref_i, y_ref_i', ...,
        y_ref_i^(r_i)``; output ``u`` (``m``).

    Notes
    -----
    The law is valid wherever ``Q(x)`` is nonsingular; it is checked at
    ``x0`` only (for the arm ``Q = M(q)^-1``, nonsingular everywhere).
    """
    f, g, h, x = check_system(f, g, h, x)
    n, m = x.numel(), h.numel()
    point = np.zeros(n) if x0 is None else check_point(x0, x)
    degrees = relative_degree(f, g, h, x, point)
    alphas = _poles_per_output(poles, degrees)
    yref = type(x).sym("yref_derivs", sum(r + 1 for r in degrees))
    v_entries, b_entries = [], []
    offset = 0
    for i, (r, alpha) in enumerate(zip(degrees, alphas)):
        v_i = yref[offset + r]
        for k in range(r):
            v_i = v_i + float(alpha[k]) * (yref[offset + k] - lie_derivative(h[i], f, x, k))
        v_entries.append(v_i)
        b_entries.append(lie_derivative(h[i], f, x, r))
        offset += r + 1
    decoupling = decoupling_matrix(f, g, h, x, degrees)
    u = ca.solve(decoupling, ca.vertcat(*v_entries) - ca.vertcat(*b_entries))
    try:
        return ca.Function(name, [x, yref], [u], ["x", "yref_derivs"], ["u"])
    except RuntimeError as exc:
        raise SymbolicError(
            "cannot build the linearizing controller",
            function=name,
            hint="f, g and h must depend on x only (no free parameter symbols)",
        ) from exc
