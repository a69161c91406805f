"""Evaluating a whole diagram: numerically block by block, or fused into CasADi.

Both evaluators take the same flat vectors -- time ``t``, continuous state ``xc``,
held outputs of periodic blocks ``held``, delay history ``hist``, parameters ``p``
and fixed external inputs ``ext`` -- and visit the output ports in the flat
system's sorted order, so they compute the same numbers.
"""

from __future__ import annotations

from typing import Any, Optional

import casadi as ca
import numpy as np

from ..errors import BlockDefinitionError
from ..framework.flat import FlatSystem
from ..framework.layout import Layout
from .block_functions import NumericLeaf, call_symbolic
from .history import delayed_value_numeric, delayed_value_symbolic


class _LazyLeaves:
    """Per-leaf numeric functions, built on first use (fused runs need few of them)."""

    def __init__(self, flat: FlatSystem, layout: Layout) -> None:
        self._flat, self._layout = flat, layout
        self._built: dict[int, NumericLeaf] = {}

    def __len__(self) -> int:
        return len(self._flat.leaves)

    def __getitem__(self, index: int) -> NumericLeaf:
        leaf = self._built.get(index)
        if leaf is None:
            leaf = self._built[index] = NumericLeaf(self._flat.leaves[index], self._layout)
        return leaf


class NumericSystem:
    """Block-by-block numeric evaluation (interpreted path, and events on both paths)."""

    def __init__(self, flat: FlatSystem, layout: Layout) -> None:
        self.flat = flat
        self.layout = layout
        self.leaves = _LazyLeaves(flat, layout)
        self._slots_of: list[list[Any]] = [[] for _ in flat.leaves]
        for slot in layout.delays:
            self._slots_of[slot.leaf].append(slot)

    def leaf_inputs(self, li: int, t: float, sig: np.ndarray, hist: np.ndarray) -> list[np.ndarray]:
        """Inputs of leaf ``li`` (regular then delayed) from a signal vector."""
        leaf = self.flat.leaves[li]
        lay = self.layout
        u = [sig[lay.signal[sid]] for sid in leaf.input_signals]
        for slot in self._slots_of[li]:
            u.append(delayed_value_numeric(t - slot.spec.delay_s, hist[slot.history], slot.width, lay.nodes))
        return u

    def signals(
        self,
        t: float,
        xc: np.ndarray,
        xd: list[np.ndarray],
        held: np.ndarray,
        hist: np.ndarray,
        p: np.ndarray,
        ext: np.ndarray,
        hitting: Optional[set[int]] = None,
    ) -> np.ndarray:
        """All signals at ``t``. Periodic leaves whose rate is in ``hitting`` are
        evaluated (and ``held`` is overwritten with their new outputs); the others
        give their held values."""
        flat, lay = self.flat, self.layout
        sig = np.full(lay.n_signals, np.nan)
        hitting = hitting or set()
        for sid in flat.order:
            s = flat.signals[sid]
            if s.leaf < 0:
                sig[lay.signal[sid]] = ext[lay.external[s.name]]
                continue
            leaf = flat.leaves[s.leaf]
            if leaf.is_periodic and leaf.rate not in hitting:
                sig[lay.signal[sid]] = held[lay.held[sid]]
                continue
            u = self.leaf_inputs(s.leaf, t, sig, hist)
            y = self.leaves[s.leaf].output(s.port, t, xc[lay.xc[s.leaf]], xd[s.leaf], u, p[lay.params[s.leaf]])
            sig[lay.signal[sid]] = y
            if leaf.is_periodic:
                held[lay.held[sid]] = y
        return sig

    def derivatives(
        self, t: float, xc: np.ndarray, xd: list[np.ndarray], sig: np.ndarray, hist: np.ndarray, p: np.ndarray
    ) -> np.ndarray:
        """Time derivative of the continuous state, given the signals at ``t``."""
        lay = self.layout
        xdot = np.empty(lay.nx)
        for li in lay.continuous_leaves:
            u = self.leaf_inputs(li, t, sig, hist)
            xdot[lay.xc[li]] = self.leaves[li].derivative(t, xc[lay.xc[li]], xd[li], u, p[lay.params[li]])
        return xdot


class FusedSystem:
    """A diagram as CasADi expression graphs: the continuous part and the events.

    Periodic blocks enter the continuous part through their held outputs; delayed
    inputs through the Chebyshev history parameters. Gives ``signals_fn`` (all
    signals) and ``ode_fn`` (state derivative), both ``f(t, xc, held, hist, p, ext)``,
    and, per set of hitting rates, :meth:`event_fn`.
    """

    def __init__(self, flat: FlatSystem, layout: Layout) -> None:
        lay = self.layout = layout
        self.flat = flat
        self.t = ca.SX.sym("t")
        self.xc = ca.SX.sym("xc", lay.nx)
        self.xd = ca.SX.sym("xd", lay.n_xd)
        self.held = ca.SX.sym("held", lay.n_held)
        self.hist = ca.SX.sym("hist", lay.n_history)
        self.p = ca.SX.sym("p", lay.n_params)
        self.ext = ca.SX.sym("ext", lay.n_external)
        self._slots_of: list[list[Any]] = [[] for _ in flat.leaves]
        for slot in lay.delays:
            self._slots_of[slot.leaf].append(slot)
        self._events: dict[frozenset[int], ca.Function] = {}
        sig, _, _ = self._lower(frozenset())
        derivs = []
        for li in lay.continuous_leaves:
            leaf = flat.leaves[li]
            derivs.append(
                self._call(leaf.block.derivative_callback, li, sig, lay.xc[li].stop - lay.xc[li].start, "derivative")
            )
        args = [self.t, self.xc, self.held, self.hist, self.p, self.ext]
        names = ["t", "xc", "held", "hist", "p", "ext"]
        xdot = ca.vertcat(*derivs) if derivs else ca.SX.zeros(0, 1)
        self.signals_fn = self._function("blockrc_signals", args, [_stack(sig)], names, ["signals"])
        self.ode_fn = self._function("blockrc_ode", args, [xdot], names, ["xdot"])

    # ------------------------------------------------------------ lowering
    def _inputs(self, li: int, sig: list[Any]) -> list[Any]:
        flat, lay = self.flat, self.layout
        leaf = flat.leaves[li]
        u = []
        for port, sid in enumerate(leaf.input_signals):
            u.append(sig[sid] if sig[sid] is not None else ca.SX.sym(f"undeclared_{port}", flat.signals[sid].width))
        for slot in self._slots_of[li]:
            u.append(delayed_value_symbolic(self.t - slot.spec.delay_s, self.hist[slot.history], slot.width, lay.nodes))
        return u

    def _call(self, callback: Any, li: int, sig: list[Any], width: int, what: str) -> Any:
        lay, leaf = self.layout, self.flat.leaves[li]
        return call_symbolic(
            callback, leaf, lay, self.t, self.xc[lay.xc[li]], self.xd[lay.xd[li]], self._inputs(li, sig),
            self.p[lay.params[li]], width, what,
        )

    def _lower(self, hitting: frozenset[int]) -> tuple[list[Any], list[Any], list[Any]]:
        """Signals, held values and discrete states after the events of ``hitting``.

        Periodic leaves of a hitting rate compute their outputs from their inputs
        (in the sorted order, so they see the new outputs of blocks before them)
        and their updates; all other periodic leaves give their held outputs.
        """
        flat, lay = self.flat, self.layout
        sig: list[Any] = [None] * len(flat.signals)
        held = [self.held[lay.held[sid]] for sid in lay.held_signals]
        held_index = {sid: k for k, sid in enumerate(lay.held_signals)}
        for sid in flat.order:
            s = flat.signals[sid]
            if s.leaf < 0:
                sig[sid] = self.ext[lay.external[s.name]]
                continue
            leaf = flat.leaves[s.leaf]
            if leaf.is_periodic and leaf.rate not in hitting:
                sig[sid] = self.held[lay.held[sid]]
                continue
            if not leaf.block.symbolic:
                raise BlockDefinitionError(
                    "a non-symbolic block cannot be fused into a CasADi function", block=leaf.path,
                    hint="use the interpreted path for this diagram",
                )
            port = leaf.block.outputs[s.port]
            sig[sid] = self._call(port.callback, s.leaf, sig, s.width, f"output {port.name!r}")
            if leaf.is_periodic:
                held[held_index[sid]] = sig[sid]
        xd = []
        for leaf in flat.leaves:
            own = self.xd[lay.xd[leaf.index]]
            if leaf.is_periodic and leaf.rate in hitting and leaf.block.update_callback is not None:
                own = self._call(leaf.block.update_callback, leaf.index, sig, own.shape[0], "update")
            xd.append(own)
        return sig, held, xd

    def event_fn(self, hitting: frozenset[int]) -> ca.Function:
        """The sample instant where the rates ``hitting`` fire, as one function.

        ``f(t, xc, xd, held, hist, p, ext) -> (signals, xd_next, held_next)``:
        all signals at ``t`` with the hitting periodic blocks evaluated, their
        discrete updates applied to ``xd`` (concatenated in ``layout.xd`` order) and
        their new outputs written into ``held``. Raises
        :class:`~blockrc.errors.BlockDefinitionError` if a block involved is not
        symbolic.
        """
        hitting = frozenset(hitting)
        if hitting not in self._events:
            sig, held, xd = self._lower(hitting)
            tag = "_".join(str(r) for r in sorted(hitting)) or "none"
            args = [self.t, self.xc, self.xd, self.held, self.hist, self.p, self.ext]
            self._events[hitting] = self._function(
                f"blockrc_event_{tag}", args, [_stack(sig), _stack(xd), _stack(held)],
                ["t", "xc", "xd", "held", "hist", "p", "ext"], ["signals", "xd_next", "held_next"],
            )
        return self._events[hitting]

    @staticmethod
    def _function(name: str, args: list[Any], outs: list[Any], names: list[str], out_names: list[str]) -> ca.Function:
        try:
            return ca.Function(name, args, outs, names, out_names)
        except RuntimeError as exc:
            raise BlockDefinitionError(
                "a block output uses an input it did not declare in depends_on",
                found=str(exc).splitlines()[0][:300],
                hint="the free symbol undeclared_<k> names the input port index; declare it with depends_on=...",
            ) from exc


def _stack(parts: list[Any]) -> Any:
    """Column of the parts (CasADi's empty slices are 1 x 0: they are left out)."""
    parts = [x for x in parts if x.numel() > 0]
    return ca.vertcat(*parts) if parts else ca.SX.zeros(0, 1)
