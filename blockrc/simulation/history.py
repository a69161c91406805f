"""Chebyshev pieces: dense output of a run and history of delayed inputs.

Each integration interval [a, b] is sampled at ``K`` Chebyshev-Lobatto nodes; a
signal on the interval is the polynomial of degree K-1 through those samples,
stored by its Chebyshev coefficients. Polynomial signals of degree < K (a ZOH
staircase and its moving averages, for instance) are represented exactly; smooth
ones to the accuracy of Chebyshev interpolation, which converges geometrically.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any, Callable, Optional

import numpy as np


@lru_cache(maxsize=None)
def unit_nodes(count: int) -> np.ndarray:
    """Chebyshev-Lobatto nodes on [0, 1], ascending, endpoints included."""
    return (1.0 - np.cos(np.pi * np.arange(count) / (count - 1))) / 2.0


@lru_cache(maxsize=None)
def fit_matrix(count: int) -> np.ndarray:
    """Matrix mapping values at :func:`unit_nodes` to Chebyshev coefficients."""
    x = 2.0 * unit_nodes(count) - 1.0
    vander = np.polynomial.chebyshev.chebvander(x, count - 1)
    return np.linalg.inv(vander)


def fit(values: np.ndarray) -> np.ndarray:
    """Chebyshev coefficients (K x width) of samples (K x width) at the unit nodes."""
    return fit_matrix(values.shape[0]) @ values


def evaluate(a: float, b: float, coefs: np.ndarray, t: Any) -> np.ndarray:
    """Evaluate a piece (coefficients K x width) at time(s) ``t`` (numeric)."""
    tt = np.asarray(t, dtype=float)
    x = (2.0 * tt - (a + b)) / (b - a) if b > a else np.zeros_like(tt)
    value = np.polynomial.chebyshev.chebval(x, coefs)
    return value.T if tt.ndim else value


def clenshaw(x: Any, coefs: list[Any]) -> Any:
    """Clenshaw's recurrence for a Chebyshev series; works on CasADi symbols."""
    b1 = 0 * x
    b2 = 0 * x
    for c in reversed(coefs[1:]):
        b1, b2 = 2 * x * b1 - b2 + c, b1
    return x * b1 - b2 + coefs[0]


#: A piece's Chebyshev coefficients, shape ``(nodes, width)``; while a whole run is
#: traced, a :class:`~blockrc.simulation.run_plan.PieceRef` naming the traced piece instead.
Coefficients = Any


@dataclass
class HistoryTrack:
    """The recorded past of one delayed input: pieces sorted by start time."""

    width: int
    nodes: int
    initial: Optional[Callable[[float], Any]]
    starts: list[float] = field(default_factory=list)
    pieces: list[tuple[float, float, Coefficients]] = field(default_factory=list)
    _vectors: dict[tuple[float, float], np.ndarray] = field(default_factory=dict, repr=False, compare=False)
    #: Counts the changes of the recorded pieces (a reader's cache is valid while it stands).
    revision: int = 0

    def add(self, a: float, b: float, coefs: Coefficients) -> None:
        """Append the piece [a, b] (must start at or after the last one's start)."""
        self.starts.append(a)
        self.pieces.append((a, b, coefs))
        self.revision += 1

    def add_initial(self, a: float, b: float) -> None:
        """Append a piece sampled from the initial history function on [a, b]."""
        times = a + (b - a) * unit_nodes(self.nodes)
        # sample the ends from inside the piece: a history may jump at its breakpoints
        inset = 1e-13 * max(1.0, abs(a), abs(b))
        times[0] += inset
        times[-1] -= inset
        if self.initial is None:
            values = np.zeros((self.nodes, self.width))
        else:
            values = np.array([np.asarray(self.initial(t), dtype=float).reshape(-1) for t in times])
            if values.shape != (self.nodes, self.width):
                values = np.broadcast_to(values.reshape(self.nodes, -1), (self.nodes, self.width)).copy()
        self.add(a, b, fit(values))

    def replace_pieces(self, pieces: list[tuple[float, float, Coefficients]]) -> None:
        """Put ``pieces`` (same starts) in place of the recorded ones."""
        self.pieces[:] = pieces
        self._vectors.clear()
        self.revision += 1

    def piece_at(self, t: float) -> tuple[float, float, Coefficients]:
        """The piece containing ``t`` (the last one starting at or before it)."""
        i = bisect.bisect_right(self.starts, t) - 1
        return self.pieces[max(i, 0)]

    def value(self, t: float) -> np.ndarray:
        a, b, coefs = self.piece_at(t)
        return evaluate(a, b, coefs, t)

    def parameter_vector(self, t_mid: float) -> np.ndarray:
        """``[a, b, coefficients (width-major)]`` of the piece at ``t_mid`` (made once per piece)."""
        return self.parameter_vector_span(t_mid)[0]

    def parameter_vector_span(self, t_mid: float) -> tuple[np.ndarray, float, float]:
        """:meth:`parameter_vector` at ``t_mid`` and the times ``[lo, hi)`` where it is the same."""
        starts = self.starts
        i = max(bisect.bisect_right(starts, t_mid) - 1, 0)
        a, b, coefs = self.pieces[i]
        key = (a, b)
        vector = self._vectors.get(key)
        if vector is None:
            vector = self._vectors[key] = np.concatenate(([a, b], coefs.T.reshape(-1)))
        lo = starts[i] if i > 0 else -np.inf
        hi = starts[i + 1] if i + 1 < len(starts) else np.inf
        return vector, lo, hi

    def forget_before(self, t: float) -> None:
        """Drop pieces that end before ``t`` (they can no longer be read)."""
        keep = 0
        while keep < len(self.pieces) - 1 and self.pieces[keep][1] < t:
            keep += 1
        if keep:
            for a, b, _ in self.pieces[:keep]:
                self._vectors.pop((a, b), None)
            del self.pieces[:keep]
            del self.starts[:keep]
            self.revision += 1


def delayed_value_symbolic(t_delayed: Any, slot_params: Any, width: int, nodes: int) -> Any:
    """CasADi expression of a delayed input from its history parameters."""
    import casadi as ca

    a, b = slot_params[0], slot_params[1]
    x = (2 * t_delayed - (a + b)) / (b - a)
    series = _clenshaw_function(nodes)  # the same expression as clenshaw(), built in C++ rather than op by op
    rows = [series(x, slot_params[2 + w * nodes : 2 + (w + 1) * nodes]) for w in range(width)]
    return ca.vertcat(*rows)


@lru_cache(maxsize=None)
def _clenshaw_function(nodes: int) -> Any:
    import casadi as ca

    x, c = ca.SX.sym("x"), ca.SX.sym("c", nodes)
    return ca.Function("blockrc_clenshaw", [x, c], [clenshaw(x, [c[k] for k in range(nodes)])])


def delayed_value_numeric(t_delayed: float, slot_params: np.ndarray, width: int, nodes: int) -> np.ndarray:
    """Numeric value of a delayed input from its history parameters."""
    a, b = slot_params[0], slot_params[1]
    coefs = slot_params[2:].reshape(width, nodes).T
    return evaluate(a, b, coefs, t_delayed)
