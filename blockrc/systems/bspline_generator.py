"""The B-spline trajectory generator of paper §2.1 (Fig. 1) as a subsystem."""

from __future__ import annotations

from typing import Any, Callable, Optional

import numpy as np
from scipy.interpolate import BSpline

from ..blocks import LagDifference, MovingAverage, ZeroOrderHold
from ..framework.checks import check_int, check_real
from ..errors import ParameterError
from ..framework.diagram import Diagram, DiagramBuilder

_NAMES = ("q", "qd", "qdd", "qddd")


def derivative_names(degree: int) -> tuple[str, ...]:
    """Output names of a generator of ``degree``: q, qd, qdd, qddd, q_d4, ..."""
    return tuple(_NAMES[i] if i < len(_NAMES) else f"q_d{i}" for i in range(degree + 1))


def steady_state_signal(
    sequence: np.ndarray, degree: int, derivative: int, knot_span_s: float, offset_s: float = 0.0
) -> Callable[[float], np.ndarray]:
    """The periodic steady state of ``d^i/dt^i (M^j H0 u)`` for a cyclic input sequence.

    With ``u_n = sequence[:, n mod N]`` held on ``[n T + offset, (n + 1) T + offset)``,
    ``y_j(t) = sum_n u_n N_j((t - offset) / T - n)`` where ``N_j`` is the cardinal
    B-spline of degree ``j`` (support [0, j + 1]). Returns ``t -> d^i y_j / dt^i`` for
    ``t <= offset`` (the history before the first hit).

    Parameters
    ----------
    sequence : ndarray, shape (m, N)
        The cyclic hold input.
    degree : int
        ``j``, the number of moving averages after the hold.
    derivative : int
        ``i <= j`` (for ``i = j`` the result is a staircase, evaluated left-continuous).
    knot_span_s, offset_s : float
        ``T`` and the hold's offset [s].
    """
    seq = np.asarray(sequence, dtype=float)
    n_cycle = seq.shape[1]
    lo, hi = -degree - 4, 1
    idx = np.arange(lo, hi + 1)
    coefs = seq[:, idx % n_cycle].T  # (n_coefs, m)
    knots = (np.arange(lo, hi + degree + 2)) * knot_span_s + offset_s
    spline = BSpline(knots, coefs, degree, extrapolate=False)
    if derivative:
        spline = spline.derivative(derivative)

    def history(t: float) -> np.ndarray:
        return np.asarray(spline(t), dtype=float).reshape(-1)

    return history


def bspline_generator(
    name: str,
    degree: int,
    knot_span_s: float,
    width: int,
    initial_sequence: Optional[Any] = None,
    offset_s: float = 0.0,
    max_derivative: Optional[int] = None,
) -> Diagram:
    """B-spline generator: ZOH and ``d`` moving averages, with all derivatives.

    The control points entering ``p`` are sampled and held for one knot span ``T``
    (zero-order hold ``H0``) and filtered by a chain of ``d`` exact moving averages
    ``M(s) = (1 - e^{-sT}) / (T s)``; the output is the uniform B-spline of degree
    ``d`` (paper §2.1, eq. 1). The derivatives are computed exactly (no numerical
    differentiation) from ``s M(s) = (1 - e^{-sT}) / T``:
    ``q^(i) = D^i M^(d-i) H0 p`` with the lag difference ``D u = (u(t) - u(t - T)) / T``.

    Ports
    -----
    p : input, width m -- control points, sampled at ``offset + k T``
    q, qd, qdd, qddd (q_d4, ...) : outputs, width m -- the spline and its
    derivatives up to order d

    Timing: the hold is periodic(T, offset); the filters are continuous.
    A control point applied at ``k T`` is reached as a via-point ``(d + 1) / 2``
    spans later (:func:`blockrc.splines.via_point_lag`).

    Parameters
    ----------
    name : str
        Subsystem name.
    degree : int
        Spline degree ``d >= 1``.
    knot_span_s : float
        Knot span ``T`` [s].
    width : int
        Number of trajectory components ``m``.
    initial_sequence : array_like, optional
        Shape (m, N): the hold input before the run, repeated cyclically
        (``u_n = initial_sequence[:, n mod N]`` for ``n < 0``), so that the generator
        starts in its periodic steady state. Default: at rest (zero).
    offset_s : float
        Offset of the hold's hits [s].
    max_derivative : int, optional
        Highest derivative to output (default ``d``); fewer outputs, fewer blocks.

    Returns
    -------
    Diagram
    """
    degree = check_int(degree, name, "degree", 1)
    n_out = degree if max_derivative is None else check_int(max_derivative, name, "max_derivative", 0)
    if n_out > degree:
        raise ParameterError("max_derivative exceeds the degree", block=name, expected=f"<= {degree}", found=n_out)
    width = check_int(width, name, "width", 1)
    T = check_real(knot_span_s, name, "knot_span_s", positive=True)
    seq = None
    if initial_sequence is not None:
        seq = np.array(initial_sequence, dtype=float)
        if seq.ndim == 1:
            seq = seq[None, :]
        if seq.ndim != 2 or seq.shape[0] != width:
            raise ParameterError(
                "initial_sequence must have shape (width, N)", block=name, parameter="initial_sequence",
                expected=f"({width}, N)", found=seq.shape,
            )

    def history(j: int, i: int) -> tuple[Optional[Callable[[float], np.ndarray]], tuple[float, ...]]:
        if seq is None:
            return None, ()
        return steady_state_signal(seq, j, i, T, offset_s), (offset_s - T,)

    b = DiagramBuilder(name)
    zoh = b.add(ZeroOrderHold("zoh", T, offset_s, width=width))
    b.export_input(zoh.input("u"), "p")
    stages = [zoh.output("y")]  # stages[j] = y_j = M^j H0 p
    for j in range(1, degree + 1):
        h, bp = history(j - 1, 0)
        ma = b.add(MovingAverage(f"ma{j}", T, initial_history=h, history_breakpoints=bp, width=width))
        b.connect(stages[-1], ma.input("u"))
        stages.append(ma.output("y"))
    names = derivative_names(degree)
    b.export_output(stages[degree], names[0])
    for i in range(1, n_out + 1):
        src = stages[degree - i]
        for k in range(1, i + 1):  # D^k M^(d-i) H0 p == d^k/dt^k y_(d-i+k)
            h, bp = history(degree - i + k - 1, k - 1)
            diff = b.add(LagDifference(f"d{i}_{k}", T, initial_history=h, history_breakpoints=bp, width=width))
            b.connect(src, diff.input("u"))
            src = diff.output("y")
        b.export_output(src, names[i])
    return b.build()
