"""Calling a CasADi function from numpy without per-call conversions.

``casadi.Function.__call__`` converts every numpy argument to a ``DM`` and every
result back (about 10 us per argument): for the small functions the scheduler
calls at every sample hit and interval, that conversion costs far more than the
evaluation. :class:`BufferedFunction` evaluates through CasADi's buffer interface
(``Function.buffer()``): the arguments are copied into preallocated contiguous
arrays, the function writes its results into preallocated arrays, and no ``DM`` is
created. Results are returned as copies, shaped as CasADi's dense matrices
(``(rows, cols)``, column vectors as 1-D arrays).

Each thread gets its own buffers, so one function can be shared by runs in
several threads.
"""

from __future__ import annotations

import threading
from typing import Any, Optional, Sequence

import casadi as ca
import numpy as np


class BufferedFunction:
    """A CasADi function called with numpy arrays through preallocated buffers.

    Parameters
    ----------
    fn : casadi.Function
        The function. Sparse outputs are densified (a thin wrapper), so every
        result has all its entries.
    outputs : sequence of str, optional
        Names of the outputs to compute (default all); the others are not
        evaluated.
    """

    def __init__(self, fn: ca.Function, outputs: Optional[Sequence[str]] = None) -> None:
        names = list(fn.name_out()) if outputs is None else list(outputs)
        if not all(fn.sparsity_out(n).is_dense() for n in names) or not all(
            fn.sparsity_in(i).is_dense() for i in range(fn.n_in())
        ):
            fn = _densified(fn, names)
            names = list(fn.name_out())
        self.function = fn
        self.name = fn.name()
        self._in_shapes = [fn.size_in(i) for i in range(fn.n_in())]
        self._out_index = [fn.index_out(n) for n in names]
        self._out_shapes = [fn.size_out(j) for j in self._out_index]
        #: Whether every input and output is a vector (the common case: filled and copied directly).
        self._vectors_in = all(r == 1 or c == 1 for r, c in self._in_shapes)
        self._columns_out = all(c == 1 for _, c in self._out_shapes)
        #: The inputs with entries (an empty one is never copied).
        self._sized_in = [i for i, (r, c) in enumerate(self._in_shapes) if r * c]
        self._index_in = {fn.name_in(i): i for i in range(fn.n_in())}
        self._local = threading.local()

    def _buffers(self) -> tuple[Any, Any, list[np.ndarray], list[np.ndarray]]:
        local = self._local
        made = getattr(local, "made", None)
        if made is None:
            buf, evaluate = self.function.buffer()
            ins = [np.zeros(r * c) for r, c in self._in_shapes]
            outs = [np.zeros(r * c) for r, c in self._out_shapes]
            for i, a in enumerate(ins):
                buf.set_arg(i, memoryview(a))  # type: ignore[arg-type]  # (numpy arrays are buffers)
            for j, o in zip(self._out_index, outs):
                buf.set_res(j, memoryview(o))  # type: ignore[arg-type]
            made = local.made = (buf, evaluate, ins, outs)
        return made

    def stats(self) -> dict[str, Any]:
        """The function's statistics from this thread's last evaluation (CasADi's
        ``stats()``; e.g. ``nsteps`` of an integrator)."""
        return dict(self._buffers()[0].stats())

    def __call__(self, *args: Any, **named: Any) -> tuple[np.ndarray, ...]:
        """Evaluate at ``args`` (in the function's input order) and the ``named``
        inputs; the results. An input never given stays zero."""
        _, evaluate, ins, outs = self._buffers()
        if self._vectors_in and not named and len(args) == len(ins):
            try:
                for i in self._sized_in:
                    ins[i][:] = args[i]  # scalars, 1-D arrays and (1, n) rows
            except ValueError:
                for i, a in enumerate(args):
                    _fill(ins[i], a, self._in_shapes[i])
            evaluate()
            if self._columns_out:
                return tuple([o.copy() for o in outs])
            return tuple(o.copy() if c == 1 else o.reshape(c, r).T.copy() for o, (r, c) in zip(outs, self._out_shapes))
        for i, a in enumerate(args):
            _fill(ins[i], a, self._in_shapes[i])
        for rest in ins[len(args):]:
            rest[:] = 0.0
        for n, a in named.items():
            j = self._index_in.get(n)
            k = self.function.index_in(n) if j is None else j  # (an unknown name: CasADi's error names the inputs)
            _fill(ins[k], a, self._in_shapes[k])
        evaluate()
        return tuple(
            o.copy() if c == 1 else o.reshape(c, r).T.copy() for o, (r, c) in zip(outs, self._out_shapes)
        )


def _fill(target: np.ndarray, a: Any, shape: tuple[int, int]) -> None:
    """Copy the argument ``a`` into the buffer ``target`` of a ``shape`` input."""
    r, c = shape
    if c == 1 or r == 1:
        try:
            target[:] = a  # scalars, 1-D arrays and (1, n) rows
            return
        except ValueError:
            target[:] = np.ravel(a)
            return
    if np.size(a) == r:  # a column for every column (as CasADi broadcasts it)
        target.reshape(c, r)[:] = np.ravel(a)
    else:  # a matrix argument: CasADi stores it column by column
        target[:] = np.asarray(a, dtype=float).ravel(order="F")


def _densified(fn: ca.Function, names: list[str]) -> ca.Function:
    """``fn`` with dense inputs and the outputs ``names`` made dense."""
    kind = ca.SX if fn.is_a("SXFunction") else ca.MX  # an SX wrapper costs nothing per call
    ins = [kind.sym(fn.name_in(i), fn.size_in(i)) for i in range(fn.n_in())]
    res = fn.call({fn.name_in(i): ins[i] for i in range(fn.n_in())})
    return ca.Function(fn.name() + "_dense", ins, [ca.densify(res[n]) for n in names],
                       list(fn.name_in()), names)


__all__ = ["BufferedFunction"]
