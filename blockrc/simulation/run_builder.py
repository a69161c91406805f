"""Building the whole-run function from a run's plan: one function per kind of unit, ``mapaccum`` over stretches.

A unit (:mod:`~blockrc.simulation.run_plan`) becomes a CasADi function

    unit(xc, xd, held, ring, tau, p, ext) -> (xc', xd', held', ring', xs, rec)

of the run's carried values -- continuous and discrete state, held outputs and
the ring of delay-history pieces still to be read -- and of its start time
``tau``: the fused event at ``tau``, then fixed-step RK4 (steps of at most
``step_s``, landing on every Chebyshev-Lobatto node of the interval), the
recorded signals at the nodes and the Chebyshev fit of each delayed input,
which enters the ring as its newest piece. ``xs`` and ``rec`` are the states and
recorded signals at the unit's recorded points.

Alike units (equal :meth:`~blockrc.simulation.run_plan.Unit.signature`) share one
function, and a stretch of alike units is one ``mapaccum`` call: a periodic run
(the paper's case: one sample instant per interval, delays of one interval) is
one unit function iterated over its intervals, so the generated C stays small
whatever the run's length.

Delayed inputs are evaluated once per unit at every time an RK4 stage or a
node needs them (one matrix product of the pieces' coefficients with the
Chebyshev basis at those times); the fused functions then see each as a
constant history piece, which removes the per-stage Chebyshev evaluation from
the right-hand side.
"""

from __future__ import annotations

import math
from typing import Any, Optional, Sequence

import casadi as ca
import numpy as np

from ..framework.layout import Layout
from .block_functions import call_symbolic
from .evaluation import FusedSystem
from .history import fit_matrix, unit_nodes
from .run_plan import Read, RunPlan, Unit
from .start_up import held_before_first_hit

#: Up to this many RK4 steps per interval the steps are separate calls (fastest);
#: longer intervals iterate the step with ``mapaccum`` per node gap (small code).
MAX_UNROLLED_STEPS = 512


def _broadcast(value: Any, n: int) -> Any:
    """``value`` for ``n`` mapped calls: CasADi repeats a column itself, but an empty one is given empty
    (its code for repeating nothing does not compile cleanly)."""
    return ca.MX(value.shape[0], n) if value.numel() == 0 else value


def constant_history(layout: Layout, values: Any) -> Any:
    """A history vector whose every piece is the constant ``values`` (SX).

    ``values`` stacks one value per delayed input and component (slots in
    ``layout.delays`` order). Each piece is the degree-0 Chebyshev series
    ``[v, 0, ..., 0]`` on ``[-1, 1]``, whose value is ``v`` at every time; the
    zeros are structural, so the fused functions simplify to reading ``v``.
    """
    parts: list[Any] = []
    off = 0
    zeros = [ca.SX(0.0)] * (layout.nodes - 1)
    for slot in layout.delays:
        parts += [ca.SX(-1.0), ca.SX(1.0)]
        for w in range(slot.width):
            parts += [values[off + w], *zeros]
        off += slot.width
    return ca.vertcat(*parts) if parts else ca.SX(0, 1)


class RunBuilder:
    """Makes the whole-run function of ``plan`` (see the module docstring).

    Parameters
    ----------
    fused : FusedSystem
        The diagram's fused functions.
    layout : Layout
        Its layout.
    plan : RunPlan
        The run's plan.
    step_s : float
        Largest RK4 step [s].
    record : sequence of int, optional
        Ids of the recorded signals; None for every signal.
    """

    def __init__(self, fused: FusedSystem, layout: Layout, plan: RunPlan, step_s: float,
                 record: Optional[Sequence[int]]) -> None:
        self.fused, self.layout, self.plan, self.step_s = fused, layout, plan, float(step_s)
        lay, flat = layout, fused.flat
        ids = range(len(flat.signals)) if record is None else record
        self.record_rows = [r for sid in ids for r in range(lay.signal[sid].start, lay.signal[sid].stop)]
        self.delay_rows = []
        for slot in lay.delays:
            sl = lay.signal[flat.leaves[slot.leaf].input_signals[slot.spec.port_index]]
            self.delay_rows += list(range(sl.start, sl.stop))
        self.probe_rows = list(dict.fromkeys(self.record_rows + self.delay_rows))
        at = {row: k for k, row in enumerate(self.probe_rows)}
        self._record_at = [at[r] for r in self.record_rows]
        self._delay_at = [at[r] for r in self.delay_rows]
        self.widths = [slot.width for slot in lay.delays]
        self.n_dv = sum(self.widths)
        self.depths = plan.depths()
        k = lay.nodes
        self._ring_at = list(np.cumsum([0] + [d * k * w for d, w in zip(self.depths, self.widths)]))
        self.n_ring = int(self._ring_at[-1])
        self._nodes = unit_nodes(k)
        self._made: dict[Any, ca.Function] = {}
        self._tags: dict[Any, int] = {}

    # ------------------------------------------------------------ the run
    def build(self) -> ca.Function:
        """``run(xc0, xd0, p, ext) -> (xs, signals, xc, xd, held)``: recorded points in columns."""
        lay = self.layout
        xc0, xd0 = ca.MX.sym("xc0", lay.nx), ca.MX.sym("xd0", lay.n_xd)
        p, ext = ca.MX.sym("p", lay.n_params), ca.MX.sym("ext", lay.n_external)
        held0 = self._initial_held_function()(xd0, p)
        carry = [xc0, xd0, held0, ca.MX(ca.DM(self.initial_ring()))]
        functions: dict[Any, ca.Function] = {}
        xs_parts, rec_parts = [], []
        for i, stretch in enumerate(self.plan.stretches()):
            signature = stretch[0].signature()
            if signature not in functions:
                functions[signature] = self.unit_function(stretch[0], f"blockrc_unit_{len(functions)}")
            fn = functions[signature]
            if len(stretch) == 1:
                out = fn(*carry, stretch[0].start, p, ext)
            else:
                n = len(stretch)
                many = fn.mapaccum(f"blockrc_units_{i}", n, [0, 1, 2, 3], [0, 1, 2, 3])
                out = many(*carry, ca.DM([[u.start for u in stretch]]), _broadcast(p, n), _broadcast(ext, n))
                out = [o[:, -1] if j < 4 else o for j, o in enumerate(out)]
            carry = list(out[:4])
            xs_parts.append(out[4])
            rec_parts.append(out[5])
        xs = ca.horzcat(*xs_parts) if xs_parts else ca.MX(lay.nx, 0)
        rec = ca.horzcat(*rec_parts) if rec_parts else ca.MX(len(self.record_rows), 0)
        return ca.Function(
            "blockrc_run", [xc0, xd0, p, ext], [xs, rec, carry[0], carry[1], carry[2]],
            ["xc0", "xd0", "p", "ext"], ["xs", "signals", "xc", "xd", "held"],
        )

    def _initial_held_function(self) -> ca.Function:
        """``(xd0, p) -> held0``: the outputs of the periodic blocks before their first hit.

        As the scheduler's start-up defines them: each periodic block's output
        callbacks at the start time with every input (regular and delayed) zero.
        """
        f, lay, flat = self.fused, self.layout, self.fused.flat
        t0 = ca.SX(self.plan.start)

        def output(leaf: Any, j: int, u: list[Any]) -> Any:
            port, sid = leaf.block.outputs[j], leaf.output_signals[j]
            return call_symbolic(
                port.callback, leaf, lay, t0, ca.SX(0, 1), f.xd[lay.xd[leaf.index]], u, f.p[lay.params[leaf.index]],
                flat.signals[sid].width, f"output {port.name!r}",
            )

        held = held_before_first_hit(lay, output, ca.SX.zeros)
        out = ca.vertcat(*held) if held else ca.SX(0, 1)
        return ca.Function("blockrc_initial_held", [f.xd, f.p], [out])

    def initial_ring(self) -> np.ndarray:
        """The ring at the start: per slot, the newest pieces of the initial history."""
        k = self.layout.nodes
        ring = np.zeros(self.n_ring)
        for s, (pieces, depth, width) in enumerate(zip(self.plan.initial_pieces, self.depths, self.widths)):
            for age in range(1, depth + 1):
                index = len(pieces) - age
                if index >= 0:
                    at = self._ring_at[s] + (age - 1) * k * width
                    ring[at : at + k * width] = np.asarray(pieces[index]).reshape(-1, order="F")
        return ring

    # ------------------------------------------------------------ one unit
    def unit_function(self, unit: Unit, name: str) -> ca.Function:
        """The function of ``unit`` and every unit alike (see the module docstring)."""
        lay = self.layout
        xc, xd, held = ca.MX.sym("xc", lay.nx), ca.MX.sym("xd", lay.n_xd), ca.MX.sym("held", lay.n_held)
        ring, tau = ca.MX.sym("ring", self.n_ring), ca.MX.sym("tau")
        p, ext = ca.MX.sym("p", lay.n_params), ca.MX.sym("ext", lay.n_external)
        xd1, held1, ring1 = xd, held, ring
        event_rec = None
        if unit.hitting is not None:
            history = _History(self, unit, unit.event_reads, ring)
            event = self.event_function(unit.hitting, history.groups)
            event_rec, xd1, held1 = event(tau, xc, xd, held, history.pt, history.basis([0.0]), p, ext)
        if unit.end is None:  # the final record, just after the event at the stop time
            xs, rec, xc1 = xc, event_rec, xc
        else:
            xs, rec, xc1, ring1 = self._interval(unit, xc, held1, ring, tau, p, ext)
        return ca.Function(
            name, [xc, xd, held, ring, tau, p, ext], [xc1, xd1, held1, ring1, xs, rec],
            ["xc", "xd", "held", "ring", "tau", "p", "ext"], ["xc_next", "xd_next", "held_next", "ring_next", "xs", "rec"],
        )

    def _interval(self, unit: Unit, xc: Any, held: Any, ring: Any, tau: Any, p: Any, ext: Any) -> tuple[Any, ...]:
        lay = self.layout
        length = float(unit.end) - unit.start  # type: ignore[arg-type]
        nodes = length * self._nodes
        nodes[-1] = length
        history = _History(self, unit, unit.interval_reads, ring)
        step, probe = self._step_function(history.groups), self._probe_function()
        value = self._value_function(history.groups)
        x, d = xc, value(history.pt, history.basis([0.0]))
        states, values = [x], [d]
        gaps = []
        for a, b in zip(nodes[:-1], nodes[1:]):
            n = max(1, math.ceil((b - a) / self.step_s - 1e-9))
            gaps.append((a, n, (b - a) / n))
        total = sum(n for _, n, _ in gaps)
        for (a, n, h), b in zip(gaps, nodes[1:]):
            if lay.nx == 0:
                d = value(history.pt, history.basis([b]))
            elif total <= MAX_UNROLLED_STEPS:
                for k in range(n):
                    s0 = a + k * h
                    x, d = step(x, d, tau + s0, h, held, history.pt, history.basis([s0 + h / 2]),
                                history.basis([s0 + h]), p, ext)
            else:
                starts = a + h * np.arange(n)
                xs_gap, ds_gap = self._steps_of(history.groups, n)(
                    x, d, tau + ca.DM(starts[None, :]), ca.DM(np.full((1, n), h)), held, history.pt,
                    history.basis(starts + h / 2), history.basis(starts + h), p, ext,
                )
                x, d = xs_gap[:, -1], ds_gap[:, -1]
            states.append(x)
            values.append(d)
        table = ca.horzcat(*[probe(tau + o, s, held, v, p, ext) for o, s, v in zip(nodes, states, values)])
        rec = table[self._record_at, :]
        ring_next = ring
        if self.widths:
            coefs = ca.mtimes(ca.DM(fit_matrix(lay.nodes)), table[self._delay_at, :].T)  # nodes x sum(widths)
            ring_next = self._push(ring, coefs)
        return ca.horzcat(*states), rec, x, ring_next

    # ------------------------------------------------------------ history
    def piece(self, ring: Any, slot: int, age: int) -> Any:
        """Piece ``age`` (1: newest) of ``slot`` in ``ring``: Chebyshev coefficients, nodes x width."""
        k, w = self.layout.nodes, self.widths[slot]
        at = self._ring_at[slot] + (age - 1) * k * w
        return ca.reshape(ring[at : at + k * w], k, w)

    def _push(self, ring: Any, coefs: Any) -> Any:
        """The ring with each slot's new piece (columns of ``coefs``) in front, its oldest dropped."""
        k = self.layout.nodes
        parts, col = [], 0
        for s, (depth, w) in enumerate(zip(self.depths, self.widths)):
            parts.append(ca.vec(coefs[:, col : col + w]))
            if depth > 1:
                at = self._ring_at[s]
                parts.append(ring[at : at + (depth - 1) * k * w])
            col += w
        return ca.vertcat(*parts)

    # ------------------------------------------------------------ the hot functions (SX)
    def _values(self, groups: Groups, pt: Any, basis: Any) -> Any:
        """The delayed inputs (slot order): rows of ``pt`` (coefficients) times their group's basis column."""
        if not groups:
            return ca.SX(0, 1)
        rows: list[Any] = [None] * self.n_dv
        for g, members in enumerate(groups):
            for r in members:
                rows[r] = ca.dot(pt[r, :].T, basis[:, g])
        return ca.vertcat(*rows)

    def _symbols(self, groups: Groups) -> tuple[Any, Any]:
        return ca.SX.sym("pt", self.n_dv, self.layout.nodes), ca.SX.sym("b", self.layout.nodes, len(groups))

    def _value_function(self, groups: Groups) -> ca.Function:
        """The delayed inputs ``(pt, b) -> d`` (see :meth:`_values`)."""
        if ("value", groups) not in self._made:
            pt, b = self._symbols(groups)
            self._made[("value", groups)] = ca.Function(
                f"blockrc_history_{self._tag(groups)}", [pt, b], [self._values(groups, pt, b)])
        return self._made[("value", groups)]

    def _step_function(self, groups: Groups) -> ca.Function:
        """One classical RK4 step ``(x, d0, t, h, held, pt, bh, b1, p, ext) -> (x(t + h), d1)``.

        ``d0`` are the delayed inputs at ``t``; ``pt`` holds their Chebyshev
        coefficients (one row per component), ``bh``, ``b1`` their groups' basis
        at ``t + h/2`` and ``t + h``; ``d1`` are the delayed inputs at ``t + h``
        (the next step's ``d0``). Common subexpressions are merged (``casadi.cse``).
        """
        if ("step", groups) not in self._made:
            f = self.fused
            x, t, h = ca.SX.sym("x", self.layout.nx), ca.SX.sym("t"), ca.SX.sym("h")
            d0 = ca.SX.sym("d0", self.n_dv)
            pt, bh = self._symbols(groups)
            b1 = ca.SX.sym("b1", bh.shape)
            dh, d1 = self._values(groups, pt, bh), self._values(groups, pt, b1)

            def ode(tt: Any, xx: Any, dd: Any) -> Any:
                return f.ode_fn(tt, xx, ca.DM.zeros(f.xd.shape[0], 1), f.held, constant_history(self.layout, dd), f.p, f.ext)

            k1 = ode(t, x, d0)
            k2 = ode(t + h / 2, x + h / 2 * k1, dh)
            k3 = ode(t + h / 2, x + h / 2 * k2, dh)
            k4 = ode(t + h, x + h * k3, d1)
            x1 = ca.cse(x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4))
            self._made[("step", groups)] = ca.Function(
                f"blockrc_step_{self._tag(groups)}", [x, d0, t, h, f.held, pt, bh, b1, f.p, f.ext], [x1, d1])
        return self._made[("step", groups)]

    def _steps_of(self, groups: Groups, n: int) -> ca.Function:
        if ("steps", groups, n) not in self._made:
            step = self._step_function(groups)
            self._made[("steps", groups, n)] = step.mapaccum(f"{step.name()}_x{n}", n, [0, 1], [0, 1])
        return self._made[("steps", groups, n)]

    def _probe_function(self) -> ca.Function:
        """The signals a unit needs at a node, ``(t, xc, held, d, p, ext)``: the recorded ones and the delayed inputs."""
        if "probe" not in self._made:
            f = self.fused
            d = ca.SX.sym("d", self.n_dv)
            sig = f.signals_fn(f.t, f.xc, ca.DM.zeros(f.xd.shape[0], 1), f.held, constant_history(self.layout, d), f.p, f.ext)
            rows = ca.cse(sig[self.probe_rows]) if self.probe_rows else ca.SX(0, 1)
            self._made["probe"] = ca.Function("blockrc_probe", [f.t, f.xc, f.held, d, f.p, f.ext], [rows])
        return self._made["probe"]

    def _tag(self, groups: Groups) -> int:
        if groups not in self._tags:
            self._tags[groups] = len(self._tags)
        return self._tags[groups]

    def event_function(self, hitting: frozenset[int], groups: Groups) -> ca.Function:
        """The fused event of ``hitting``, delayed inputs from ``pt`` and ``b``: ``-> (rec, xd_next, held_next)``."""
        if ("event", hitting, groups) not in self._made:
            f = self.fused
            pt, b = self._symbols(groups)
            hist = constant_history(self.layout, self._values(groups, pt, b))
            sig, xd, held = f.event_fn(hitting)(f.t, f.xc, f.xd, f.held, hist, f.p, f.ext)
            rec = sig[self.record_rows] if self.record_rows else ca.SX(0, 1)
            rec, xd, held = (ca.cse(e) for e in (rec, xd, held))
            tag = "_".join(str(r) for r in sorted(hitting)) or "none"
            self._made[("event", hitting, groups)] = ca.Function(
                f"blockrc_event_{tag}_{self._tag(groups)}", [f.t, f.xc, f.xd, f.held, pt, b, f.p, f.ext], [rec, xd, held])
        return self._made[("event", hitting, groups)]


Groups = tuple[tuple[int, ...], ...]


class _History:
    """The delayed inputs of one unit: their pieces' coefficients and the Chebyshev basis at any offset.

    Components (slots and their widths, in slot order) whose reads share the
    delay and the piece's bounds form a *group*: one basis column serves them all.
    """

    def __init__(self, builder: RunBuilder, unit: Unit, reads: Sequence[Read], ring: Any) -> None:
        lay = builder.layout
        self.unit, self.nodes = unit, lay.nodes
        by_slot = {r.slot: r for r in reads}
        first_row = list(np.cumsum([0] + builder.widths))
        keys: dict[tuple[float, float, float], list[int]] = {}
        for slot in range(len(builder.widths)):
            r = by_slot[slot]
            key = (lay.delays[slot].spec.delay_s, r.a, r.b)
            keys.setdefault(key, []).extend(range(first_row[slot], first_row[slot + 1]))
        self.keys = list(keys)
        self.groups: Groups = tuple(tuple(rows) for rows in keys.values())
        pieces = [builder.piece(ring, s, unit.age(by_slot[s])).T for s in range(len(builder.widths))]
        self.pt = ca.vertcat(*pieces) if pieces else ca.MX(0, lay.nodes)

    def basis(self, offsets: Any) -> ca.DM:
        """The basis at ``unit.start + offsets``: nodes x groups for one offset, else nodes x (groups * n)."""
        offsets = np.atleast_1d(np.asarray(offsets, dtype=float))
        cols = []
        for o in offsets:
            for delay_s, a, b in self.keys:
                t = self.unit.start + o - delay_s
                x = (2.0 * t - (a + b)) / (b - a) if b > a else 0.0
                cols.append(np.polynomial.chebyshev.chebvander(np.array([x]), self.nodes - 1)[0])
        return ca.DM(np.array(cols).T if cols else np.zeros((self.nodes, 0)))
