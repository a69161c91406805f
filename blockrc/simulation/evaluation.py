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


class NumericSystem:
    """Block-by-block numeric evaluation (interpreted path, and events on both paths)."""

    def __init__(self, flat: FlatSystem, layout: Layout) -> None:
        self.flat = flat
        self.layout = layout
        self.leaves = [NumericLeaf(leaf, layout) for leaf in flat.leaves]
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
    """The continuous part of a diagram as one CasADi expression graph.

    Periodic blocks enter through their held outputs; delayed inputs through the
    Chebyshev history parameters. Gives ``signals_fn`` (all signals) and
    ``ode_fn`` (state derivative), both ``f(t, xc, held, hist, p, ext)``.
    """

    def __init__(self, flat: FlatSystem, layout: Layout) -> None:
        lay = layout
        self.t = t = ca.SX.sym("t")
        self.xc = xc = ca.SX.sym("xc", lay.nx)
        self.held = held = ca.SX.sym("held", lay.n_held)
        self.hist = hist = ca.SX.sym("hist", lay.n_history)
        self.p = p = ca.SX.sym("p", lay.n_params)
        self.ext = ext = ca.SX.sym("ext", lay.n_external)
        slots_of: list[list[Any]] = [[] for _ in flat.leaves]
        for slot in lay.delays:
            slots_of[slot.leaf].append(slot)
        sig: list[Any] = [None] * len(flat.signals)
        empty = ca.SX.zeros(0, 1)

        def inputs(li: int) -> list[Any]:
            leaf = flat.leaves[li]
            u = []
            for port, sid in enumerate(leaf.input_signals):
                u.append(sig[sid] if sig[sid] is not None else ca.SX.sym(f"undeclared_{port}", flat.signals[sid].width))
            for slot in slots_of[li]:
                u.append(delayed_value_symbolic(t - slot.spec.delay_s, hist[slot.history], slot.width, lay.nodes))
            return u

        for sid in flat.order:
            s = flat.signals[sid]
            if s.leaf < 0:
                sig[sid] = ext[lay.external[s.name]]
                continue
            leaf = flat.leaves[s.leaf]
            if leaf.is_periodic:
                sig[sid] = held[lay.held[sid]]
                continue
            port = leaf.block.outputs[s.port]
            sig[sid] = call_symbolic(
                port.callback, leaf, lay, t, xc[lay.xc[s.leaf]], empty, inputs(s.leaf), p[lay.params[s.leaf]],
                s.width, f"output {port.name!r}",
            )
        derivs = []
        for li in lay.continuous_leaves:
            leaf = flat.leaves[li]
            derivs.append(
                call_symbolic(
                    leaf.block.derivative_callback, leaf, lay, t, xc[lay.xc[li]], empty, inputs(li), p[lay.params[li]],
                    lay.xc[li].stop - lay.xc[li].start, "derivative",
                )
            )
        args = [t, xc, held, hist, p, ext]
        names = ["t", "xc", "held", "hist", "p", "ext"]
        all_sig = ca.vertcat(*sig) if sig else ca.SX.zeros(0, 1)
        xdot = ca.vertcat(*derivs) if derivs else ca.SX.zeros(0, 1)
        try:
            self.signals_fn = ca.Function("blockrc_signals", args, [all_sig], names, ["signals"])
            self.ode_fn = ca.Function("blockrc_ode", args, [xdot], names, ["xdot"])
        except RuntimeError as exc:
            raise BlockDefinitionError(
                "a block output uses an input it did not declare in depends_on",
                found=str(exc).splitlines()[0][:300],
                hint="the free symbol undeclared_<k> names the input port index; declare it with depends_on=...",
            ) from exc
