"""Evaluating a whole diagram: numerically block by block, or fused into CasADi.

Both evaluators take the same flat vectors -- time ``t``, continuous state ``xc``,
held outputs of periodic blocks ``held``, delay history ``hist``, parameters ``p``
and fixed external inputs ``ext`` -- and visit the output ports in the flat
system's sorted order, so they compute the same numbers.
"""

from __future__ import annotations

from typing import Any, NamedTuple, Optional, Sequence

import casadi as ca
import numpy as np

from ..errors import BlockDefinitionError
from ..framework.flat import FlatSystem
from ..framework.layout import Layout
from .block_functions import NumericLeaf, call_symbolic
from .history import delayed_value_numeric, delayed_value_symbolic


def actions_by_leaf(layout: Layout) -> dict[int, list[tuple[int, str, Any]]]:
    """Per leaf with events: ``(action index, "witness" | "time", slot)`` in
    declaration order (witnesses, then time events)."""
    out: dict[int, list[tuple[int, str, Any]]] = {}
    for w in layout.witnesses:
        out.setdefault(w.leaf, []).append((w.k, "witness", w))
    for e in layout.time_events:
        n_w = len(layout.flat.leaves[e.leaf].block.witnesses)
        out.setdefault(e.leaf, []).append((n_w + e.k, "time", e))
    return out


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
        self._actions_of = actions_by_leaf(layout)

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
        res: Optional[Sequence[Any]] = None,
    ) -> np.ndarray:
        """All signals at ``t``. Periodic leaves whose rate is in ``hitting`` are
        evaluated (and ``held`` is overwritten with their new outputs); the others
        give their held values. ``res`` holds the run resource of each leaf."""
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
            y = self.leaves[s.leaf].output(
                s.port, t, xc[lay.xc[s.leaf]], xd[s.leaf], u, p[lay.params[s.leaf]], _res(res, s.leaf)
            )
            sig[lay.signal[sid]] = y
            if leaf.is_periodic:
                held[lay.held[sid]] = y
        return sig

    def derivatives(
        self, t: float, xc: np.ndarray, xd: list[np.ndarray], sig: np.ndarray, hist: np.ndarray, p: np.ndarray,
        res: Optional[Sequence[Any]] = None,
    ) -> np.ndarray:
        """Time derivative of the continuous state, given the signals at ``t``."""
        lay = self.layout
        xdot = np.empty(lay.nx)
        for li in lay.continuous_leaves:
            u = self.leaf_inputs(li, t, sig, hist)
            xdot[lay.xc[li]] = self.leaves[li].derivative(t, xc[lay.xc[li]], xd[li], u, p[lay.params[li]], _res(res, li))
        return xdot

    def witness_values(
        self, t: float, xc: np.ndarray, xd: list[np.ndarray], sig: np.ndarray, hist: np.ndarray, p: np.ndarray,
        res: Optional[Sequence[Any]] = None,
    ) -> np.ndarray:
        """Every guard element at ``t``, given the signals there (``layout.witnesses`` order)."""
        lay = self.layout
        g = np.empty(lay.n_witness)
        for slot in lay.witnesses:
            li = slot.leaf
            u = self.leaf_inputs(li, t, sig, hist)
            g[slot.elements] = self.leaves[li].guard(slot.k, t, xc[lay.xc[li]], xd[li], u, p[lay.params[li]], _res(res, li))
        return g

    def apply_actions(
        self, t: float, xc: np.ndarray, xd: list[np.ndarray], sig: np.ndarray, hist: np.ndarray, p: np.ndarray,
        fired: np.ndarray, timed: np.ndarray, res: Optional[Sequence[Any]] = None,
    ) -> tuple[np.ndarray, list[np.ndarray]]:
        """The states after the fired witness elements and time events (rule E3).

        Every action sees the inputs just before the event; the actions of one
        block are applied in declaration order (witnesses, then time events), each
        on the block's state left by the one before.
        """
        lay = self.layout
        new_xc = xc.copy()
        new_xd = list(xd)
        for li, actions in self._actions_of.items():
            own_xc, own_xd = xc[lay.xc[li]], xd[li]
            u = None
            for k, kind, ref in actions:
                if kind == "witness":
                    mask = fired[ref.elements]
                    if not mask.any():
                        continue
                else:
                    mask = None
                    if not timed[ref.index]:
                        continue
                if u is None:
                    u = self.leaf_inputs(li, t, sig, hist)
                own_xc, own_xd = self.leaves[li].act(
                    k, t, own_xc, own_xd, u, p[lay.params[li]], _res(res, li), None if mask is None else mask.astype(float)
                )
            new_xc[lay.xc[li]] = own_xc
            new_xd[li] = own_xd
        return new_xc, new_xd

    def next_times(
        self, t: float, xc: np.ndarray, xd: list[np.ndarray], p: np.ndarray, res: Optional[Sequence[Any]] = None
    ) -> np.ndarray:
        """The instant announced by every time event (``layout.time_events`` order)."""
        lay = self.layout
        out = np.full(lay.n_time_events, np.inf)
        for slot in lay.time_events:
            li = slot.leaf
            out[slot.index] = self.leaves[li].next_time(slot.k, t, xc[lay.xc[li]], xd[li], p[lay.params[li]], _res(res, li))
        return out


def _res(res: Optional[Sequence[Any]], leaf: int) -> Any:
    return None if res is None else res[leaf]


class FusedSystem:
    """A diagram as CasADi expression graphs: the continuous part and the events.

    Periodic blocks enter the continuous part through their held outputs; delayed
    inputs through the Chebyshev history parameters. Gives ``signals_fn`` (all
    signals) and ``ode_fn`` (state derivative), both
    ``f(t, xc, xd, held, hist, p, ext)`` (the discrete state is constant between
    events), per set of hitting rates :meth:`event_fn`, and the state- and
    time-event functions :meth:`event_functions`.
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
        self._events: dict[Any, Any] = {}
        self._event_functions: Optional[tuple[ca.Function, ca.Function, ca.Function]] = None
        sig, _, _ = self._lower(frozenset())
        self._continuous_signals = sig
        derivs = []
        for li in lay.continuous_leaves:
            leaf = flat.leaves[li]
            derivs.append(
                self._call(leaf.block.derivative_callback, li, sig, lay.xc[li].stop - lay.xc[li].start, "derivative")
            )
        args = [self.t, self.xc, self.xd, self.held, self.hist, self.p, self.ext]
        names = ["t", "xc", "xd", "held", "hist", "p", "ext"]
        self._xdot = xdot = ca.vertcat(*derivs) if derivs else ca.SX.zeros(0, 1)
        self.signals_fn = self._function("blockrc_signals", args, [_stack(sig)], names, ["signals"])
        self.ode_fn = self._function("blockrc_ode", args, [xdot], names, ["xdot"])

    def continuous_part_reads(self, held: list[int], xd: list[int], columns: Any) -> bool:
        """Whether the state derivative or the signal ``columns`` (e.g. the ones the
        delay history records) depend on the ``held`` and ``xd`` entries."""
        exprs = ca.vertcat(self._xdot, _stack(self._continuous_signals)[list(columns)])
        symbols = ca.vertcat(*([self.held[i] for i in held] + [self.xd[i] for i in xd]))
        return bool(symbols.numel()) and bool(ca.depends_on(exprs, symbols))

    @property
    def constant_between_events(self) -> bool:
        """Whether no signal varies between events: no continuous state, and no
        signal depends on time directly."""
        return self.layout.nx == 0 and not ca.depends_on(_stack(self._continuous_signals), self.t)

    # ------------------------------------------------------------ events
    @property
    def has_events(self) -> bool:
        """Whether any block declares witnesses or time events."""
        return bool(self.layout.n_witness or self.layout.n_time_events)

    def event_functions(self) -> tuple[ca.Function, ca.Function, ca.Function]:
        """The state- and time-event functions of the diagram (built on first use).

        * ``witness(t, xc, xd, held, hist, p, ext) -> (g, g_rate)``: every guard
          element and its total time derivative along the flow;
        * ``action(t, xc, xd, held, hist, p, ext, fired, timed) -> (signals, xc, xd)``:
          the signals just before an event and the states after the witness
          elements ``fired`` (0/1 per element) and time events ``timed`` (0/1 per
          event) act (rule E3);
        * ``next_time(t, xc, xd, p) -> times``: the instant each time event announces.
        """
        if self._event_functions is None:
            self._event_functions = self._build_event_functions()
        return self._event_functions

    def _build_event_functions(self) -> tuple[ca.Function, ca.Function, ca.Function]:
        lay, flat = self.layout, self.flat
        sig = self._continuous_signals
        guards = []
        for slot in lay.witnesses:
            w = slot.elements.stop - slot.elements.start
            guards.append(self._call(slot.spec.guard, slot.leaf, sig, w, f"witness {slot.spec.name!r}"))
        g = _stack(guards)
        z = ca.vertcat(self.t, self.xc)
        rate = ca.jtimes(g, z, ca.vertcat(1, self._xdot)) if g.numel() else ca.SX.zeros(0, 1)
        args = [self.t, self.xc, self.xd, self.held, self.hist, self.p, self.ext]
        names = ["t", "xc", "xd", "held", "hist", "p", "ext"]
        witness = self._function("blockrc_witness", args, [g, rate], names, ["g", "g_rate"])
        fired = ca.SX.sym("fired", lay.n_witness)
        timed = ca.SX.sym("timed", lay.n_time_events)
        new_xc = [self.xc[lay.xc[i]] for i in range(len(flat.leaves))]
        new_xd = [self.xd[lay.xd[i]] for i in range(len(flat.leaves))]
        for li, actions in actions_by_leaf(lay).items():
            leaf = flat.leaves[li]
            own_xc, own_xd = new_xc[li], new_xd[li]
            for _, kind, slot in actions:
                if kind == "witness":
                    mask = fired[slot.elements]
                    active = ca.sum1(mask) > 0
                    spec = slot.spec
                else:
                    mask, active, spec = None, timed[slot.index] > 0, slot.spec
                u = self._inputs(li, sig)
                pl = self.p[lay.params[li]]
                what = f"{kind} event {spec.name!r}"
                if spec.reset is not None:
                    value = call_symbolic(
                        spec.reset, leaf, lay, self.t, own_xc, own_xd, u, pl, own_xc.shape[0], f"reset of {what}", mask
                    )
                    next_xc = ca.if_else(active, value, own_xc)
                else:
                    next_xc = own_xc
                if spec.update is not None:
                    value = call_symbolic(
                        spec.update, leaf, lay, self.t, own_xc, own_xd, u, pl, own_xd.shape[0], f"update of {what}", mask
                    )
                    own_xd = ca.if_else(active, value, own_xd)
                own_xc = next_xc
            new_xc[li], new_xd[li] = own_xc, own_xd
        action = self._function(
            "blockrc_action", [*args, fired, timed], [_stack(sig), _stack(new_xc), _stack(new_xd)],
            [*names, "fired", "timed"], ["signals", "xc_next", "xd_next"],
        )
        times = []
        for event in lay.time_events:
            li = event.leaf
            nt = event.spec.next_time
            times.append(self._call(lambda t, x, u, p, nt=nt: nt(t, x, p), li, sig, 1, f"next_time of {event.spec.name!r}"))
        next_time = self._function(
            "blockrc_next_time", [self.t, self.xc, self.xd, self.held, self.hist, self.p, self.ext], [_stack(times)],
            names, ["times"],
        )
        return witness, action, next_time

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

    def _call(self, callback: Any, li: int, sig: list[Any], width: int, what: str, fired: Any = None) -> Any:
        lay, leaf = self.layout, self.flat.leaves[li]
        return call_symbolic(
            callback, leaf, lay, self.t, self.xc[lay.xc[li]], self.xd[lay.xd[li]], self._inputs(li, sig),
            self.p[lay.params[li]], width, what, fired,
        )

    def _lower(
        self, hitting: frozenset[int], given: Optional[dict[int, Any]] = None
    ) -> tuple[list[Any], list[Any], list[Any]]:
        """Signals, held values and discrete states after the events of ``hitting``.

        Periodic leaves of a hitting rate compute their outputs from their inputs
        (in the sorted order, so they see the new outputs of blocks before them)
        and their updates; all other periodic leaves give their held outputs.
        ``given`` maps signals computed outside (the outputs of non-symbolic
        blocks) to the symbols that stand for them; those leaves keep their
        discrete state (it is updated outside too).
        """
        flat, lay = self.flat, self.layout
        given = given or {}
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
            if sid in given:
                sig[sid] = given[sid]
                if leaf.is_periodic:
                    held[held_index[sid]] = sig[sid]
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
            if (leaf.is_periodic and leaf.rate in hitting and leaf.block.update_callback is not None
                    and leaf.block.symbolic):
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
            self._events[hitting] = self._hit_function("blockrc_event", hitting)
        return self._events[hitting]

    def _hit_function(self, prefix: str, hitting: frozenset[int], given: Optional[dict[int, Any]] = None,
                      given_sym: Any = None) -> ca.Function:
        """``(t, xc, xd, held, hist, p, ext[, given]) -> (signals, xd_next, held_next)`` for a hit of ``hitting``."""
        sig, held, xd = self._lower(hitting, given)
        tag = "_".join(str(r) for r in sorted(hitting)) or "none"
        args = [self.t, self.xc, self.xd, self.held, self.hist, self.p, self.ext]
        names = ["t", "xc", "xd", "held", "hist", "p", "ext"]
        if given_sym is not None:
            args, names = [*args, given_sym], [*names, "given"]
        return self._function(f"{prefix}_{tag}", args, [_stack(sig), _stack(xd), _stack(held)], names,
                              ["signals", "xd_next", "held_next"])

    def opaque_hit_fn(self, hitting: frozenset[int]) -> Optional[OpaqueHit]:
        """:meth:`event_fn` for a hit that involves non-symbolic periodic blocks.

        Their outputs are computed outside and passed in as the extra argument
        ``given`` (the signals :attr:`OpaqueHit.outside`, concatenated), except
        outputs declared with a ``state_slice``, read from the discrete state; their
        discrete updates are left to the caller: ``f(t, xc, xd, held, hist, p, ext,
        given) -> (signals, xd_next, held_next)``. The inputs that outputs with
        feedthrough need come first from :attr:`OpaqueHit.inputs` (same arguments,
        ``given`` holding the outputs without feedthrough). None when such an input
        depends on an output with feedthrough of a non-symbolic block, or is a
        delayed read (block by block then).
        """
        hitting = frozenset(hitting)
        key = ("opaque", hitting)
        if key not in self._events:
            self._events[key] = self._opaque_hit(hitting)
        return self._events[key]

    def _opaque_hit(self, hitting: frozenset[int]) -> Optional["OpaqueHit"]:
        flat, lay = self.flat, self.layout
        sids = [
            sid for leaf in flat.leaves if leaf.is_periodic and leaf.rate in hitting and not leaf.block.symbolic
            for sid in leaf.output_signals
        ]
        port_of = {sid: flat.leaves[flat.signals[sid].leaf].block.outputs[flat.signals[sid].port] for sid in sids}
        from_state = {sid: self._state_output(sid) for sid in sids}
        # the given values: outputs without feedthrough first (known before the hit), then the others
        outside = [sid for sid in sids if from_state[sid] is None and not port_of[sid].depends_on]
        feeding = [sid for sid in sids if from_state[sid] is None and port_of[sid].depends_on]
        given_sym = ca.SX.sym("given", sum(flat.signals[sid].width for sid in outside + feeding))
        given, off = {}, 0
        for sid in outside + feeding:
            w = flat.signals[sid].width
            given[sid] = given_sym[off:off + w]
            off += w
        for sid in sids:
            if from_state[sid] is not None:  # read from the block's discrete state
                given[sid] = self.xd[lay.xd[flat.signals[sid].leaf]][from_state[sid]]
        sig, held, xd = self._lower(hitting, given)
        args = [self.t, self.xc, self.xd, self.held, self.hist, self.p, self.ext, given_sym]
        names = ["t", "xc", "xd", "held", "hist", "p", "ext", "given"]
        tag = "_".join(str(r) for r in sorted(hitting)) or "none"
        inputs, ports = None, []
        if feeding:
            fed = ca.vertcat(*[given[sid] for sid in feeding])
            needed = []
            for sid in feeding:
                leaf = flat.leaves[flat.signals[sid].leaf]
                deps = port_of[sid].depends_on
                if any(k >= len(leaf.input_signals) for k in deps):
                    return None  # a delayed read: from the history, block by block
                known = []  # the input ports known before the output: the others are NaN, as block by block
                for k, source in enumerate(leaf.input_signals):
                    if sig[source] is None or ca.depends_on(sig[source], fed):
                        if k in deps:
                            return None  # one non-symbolic output feeds another through: block by block
                        continue
                    known.append(k)
                    needed.append(sig[source])
                ports.append(known)
            inputs = self._function(f"blockrc_hit_inputs_{tag}", args, [_stack(needed)], names, ["inputs"])
        hit = self._function(f"blockrc_hit_{tag}", args, [_stack(sig), _stack(xd), _stack(held)], names,
                             ["signals", "xd_next", "held_next"])
        return OpaqueHit(hit, outside + feeding, len(outside), inputs, ports)

    def _state_output(self, sid: int) -> Optional[slice]:
        """The discrete-state entries signal ``sid`` is read from (``state_slice``), or None."""
        s = self.flat.signals[sid]
        return self.flat.leaves[s.leaf].block.outputs[s.port].state_slice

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


class OpaqueHit(NamedTuple):
    """A sample hit with non-symbolic periodic blocks as compiled functions (:meth:`FusedSystem.opaque_hit_fn`)."""

    #: ``(t, xc, xd, held, hist, p, ext, given) -> (signals, xd_next, held_next)``.
    hit: Any
    #: The signals of ``given``, in order: outputs without feedthrough, then outputs with it.
    outside: list[int]
    #: How many of them have no feedthrough (computed before the hit).
    known: int
    #: ``(t, ..., given) -> inputs``: the inputs of the blocks whose outputs have
    #: feedthrough, the ports :attr:`ports` lists, concatenated; None when there are none.
    inputs: Any = None
    #: Per output with feedthrough, the input ports known before it (the others are NaN).
    ports: list[list[int]] = []


def _stack(parts: list[Any]) -> Any:
    """Column of the parts (CasADi's empty slices are 1 x 0: they are left out)."""
    parts = [x for x in parts if x.numel() > 0]
    return ca.vertcat(*parts) if parts else ca.SX.zeros(0, 1)
