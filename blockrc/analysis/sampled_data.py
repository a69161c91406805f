"""The exact discrete equivalent of a linearised sampled-data diagram.

A diagram with continuous states, periodic blocks and delayed reads of whole base
periods is, once linearised, linear and time-invariant between two ticks of its
clock. This module builds its discrete equivalent at the base period ``h`` (the
clock's tick) and lifts the ticks of one hyperperiod into one map
(``docs/stability.md``, section 3):

1. The continuous part is linearised at the operating point,
   ``x' = A x + B_w w + B_v v``, every signal ``s = C x + D_w w + D_v v``, with
   ``w = [held, u]`` (held outputs of periodic blocks and exported inputs, constant
   over a tick) and ``v`` the delayed reads.
2. A read ``s(t - n h)`` is the signal ``s`` of the interval ``n`` ticks ago: a
   *copy* of the linear equations started from the continuous state and the
   ``w`` of that interval. The state keeps the copies' components that reach the
   present (found on the Jacobians' nonzero pattern).
3. The stacked copies are discretised exactly over one tick (``expm`` of
   ``[[A, B], [0, 0]] h``, the zero-order-hold formula of ``control.c2d``); a tick
   with a sample hit first applies the linearised event.

:func:`discretize` returns the matrices; :func:`blockrc.analysis.linearize`
wraps them into a ``control.StateSpace``.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from math import gcd
from typing import Any, Optional

import casadi as ca
import numpy as np
from scipy.linalg import expm

from ..errors import DiagramError
from ..framework.layout import Layout
from ..framework.sample_time import to_fraction
from ..simulation.evaluation import FusedSystem
from .fused_calls import continuous_part, sample_instant


@dataclass(frozen=True)
class DiscreteEquivalent:
    """``z+ = A z + B u``, ``y = C z + D u`` over one hyperperiod, with names."""

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: np.ndarray
    dt: float
    state_names: list[str]
    output_names: list[str]


@dataclass(frozen=True)
class _Delay:
    """One delayed read: its slice of ``v``, its source signal's slice, its delay in ticks."""

    v: slice
    source: slice
    ticks: int
    block: str


class _Copies:
    """Which components of each copy (``j`` ticks ago) reach the present."""

    def __init__(self) -> None:
        self.x: dict[int, set[int]] = {}
        self.s: dict[int, set[int]] = {}
        self.w: dict[int, bool] = {}
        self.v: dict[int, set[int]] = {}

    def depth(self) -> int:
        used = [j for j, xs in self.x.items() if xs] + [j for j, w in self.w.items() if w]
        return max(used, default=0)


def hold_values(layout: Layout, values: Any) -> Any:
    """The history parameter vector whose every delayed read equals ``values`` (CasADi or numeric).

    Each piece is the constant polynomial on ``[0, 1]``, so the delayed read is
    exactly the given value (the Chebyshev series ``c0 + 0 T1 + ...``).
    """
    parts: list[Any] = []
    off = 0
    for slot in layout.delays:
        parts += [0.0, 1.0]
        for c in range(slot.width):
            parts.append(values[off + c])
            parts += [0.0] * (layout.nodes - 1)
        off += slot.width
    if isinstance(values, (ca.SX, ca.MX)):
        return ca.vertcat(*[ca.SX(p) if isinstance(p, float) else p for p in parts]) if parts else ca.SX.zeros(0, 1)
    return np.array(parts, dtype=float)


def _delays(fused: FusedSystem, layout: Layout, tick: Fraction) -> list[_Delay]:
    flat = fused.flat
    out: list[_Delay] = []
    off = 0
    for slot in layout.delays:
        leaf = flat.leaves[slot.leaf]
        ratio = to_fraction(slot.spec.delay_s) / tick
        if ratio.denominator != 1 or ratio < 1:
            raise DiagramError(
                "a delayed read of the sampled-data linearisation must be a whole number of base periods",
                block=leaf.path, port=leaf.block.input_names[slot.spec.port_index],
                expected=f"a multiple of the base period {float(tick):g} s", found=f"delay {slot.spec.delay_s:g} s",
                hint="make the delay a multiple of a sample period of the diagram",
            )
        sid = leaf.input_signals[slot.spec.port_index]
        out.append(_Delay(slice(off, off + slot.width), layout.signal[sid], int(ratio), leaf.path))
        off += slot.width
    return out


def operating_delayed_values(
    fused: FusedSystem, layout: Layout, t0: float, start_s: float, xc0: np.ndarray, held0: np.ndarray, p: np.ndarray,
    ext0: np.ndarray,
) -> np.ndarray:
    """The delayed reads at the operating point.

    A read that falls before the start of the run (``t0 - delay < start_s``) is the
    block's initial history there (zero where none is declared); any other read is
    the current value of its source signal at the operating point (the delayed
    value of a signal at rest), found by substitution, one delay deeper each time.
    """
    values = np.zeros(sum(slot.width for slot in layout.delays))
    from_history = np.zeros(values.size, dtype=bool)
    off = 0
    for slot in layout.delays:
        history = slot.spec.initial_history
        if t0 - slot.spec.delay_s < start_s:
            from_history[off: off + slot.width] = True
            if history is not None:
                values[off: off + slot.width] = np.broadcast_to(
                    np.asarray(history(t0 - slot.spec.delay_s), dtype=float).reshape(-1), (slot.width,))
        off += slot.width
    if from_history.all():
        return values
    sources = []
    for slot in layout.delays:
        leaf = fused.flat.leaves[slot.leaf]
        sources.append(layout.signal[leaf.input_signals[slot.spec.port_index]])
    for _ in range(len(layout.delays) + 1):
        _, sig = continuous_part(fused, t0, xc0, np.zeros(layout.n_xd), held0, hold_values(layout, values), p, ext0)
        sig = np.asarray(sig, dtype=float).reshape(-1)
        current = np.concatenate([sig[sl] for sl in sources])
        values = np.where(from_history, values, current)
    return values


def _dense(m: Any, rows: int, cols: int) -> np.ndarray:
    return np.asarray(ca.DM(m), dtype=float).reshape(rows, cols) if rows and cols else np.zeros((rows, cols))


def discretize(
    fused: FusedSystem, layout: Layout, t0: float, xc0: np.ndarray, xd0: np.ndarray, p: np.ndarray, ext0: np.ndarray,
    out_slices: list[slice], out_names: list[str], state_names_xc: list[str], state_names_xd: list[str],
    held_names: list[str], start_s: float = 0.0, max_copies: Optional[int] = None,
) -> DiscreteEquivalent:
    """The linearised sampled-data diagram as a discrete system over one hyperperiod.

    ``start_s`` is the start time of the run the operating point belongs to (the
    context's time): delayed reads before it come from the initial histories.
    """
    flat = fused.flat
    clock = flat.clock
    tick = clock.tick
    h = float(tick)
    nx, nxd, nh, nu = layout.nx, layout.n_xd, layout.n_held, layout.n_external
    nw = nh + nu
    delays = _delays(fused, layout, tick)
    nv = sum(d.v.stop - d.v.start for d in delays)
    k0 = clock.ticks_at_or_after(to_fraction(t0))

    # ---- the operating point: held outputs as every rate fires at t0 from the context's states, delayed reads
    all_rates = frozenset(range(len(flat.rates)))
    v0 = operating_delayed_values(fused, layout, t0, start_s, xc0, np.zeros(nh), p, ext0)
    _, _, held0 = sample_instant(fused, all_rates, clock.to_time(k0), xc0, xd0, np.zeros(nh), hold_values(layout, v0),
                                 p, ext0)
    held0 = np.asarray(held0, dtype=float).reshape(-1)
    v0 = operating_delayed_values(fused, layout, t0, start_s, xc0, held0, p, ext0)
    w0 = np.concatenate([held0, ext0])

    # ---- Jacobians of the continuous part (time frozen at t0)
    xs, hs, us, vs = ca.SX.sym("xc", nx), ca.SX.sym("held", nh), ca.SX.sym("u", nu), ca.SX.sym("v", nv)
    xds = ca.SX.sym("xd", nxd)
    ws = ca.vertcat(hs, us)
    xdot, sig = continuous_part(fused, t0, xs, xds, hs, hold_values(layout, vs), p, us)
    ns = layout.n_signals
    jac = ca.Function("sampled_data_continuous", [xs, hs, us, vs, xds],
                      [ca.jacobian(xdot, xs), ca.jacobian(xdot, ws), ca.jacobian(xdot, vs),
                       ca.jacobian(sig, xs), ca.jacobian(sig, ws), ca.jacobian(sig, vs)])
    ja = jac(xc0, held0, ext0, v0, xd0)
    A, Bw, Bv = _dense(ja[0], nx, nx), _dense(ja[1], nx, nw), _dense(ja[2], nx, nv)
    Cx, Cw, Cv = _dense(ja[3], ns, nx), _dense(ja[4], ns, nw), _dense(ja[5], ns, nv)

    # ---- events of the hyperperiod, linearised at their instants
    period_ticks = [int(r.period / tick) for r in flat.rates]
    hyper = 1
    for n in period_ticks:
        hyper = hyper // gcd(hyper, n) * n
    event_jacobians: dict[tuple[frozenset[int], int], list[np.ndarray]] = {}
    ticks = []
    for k in range(k0, k0 + hyper):
        hitting = frozenset(r for r in range(len(flat.rates)) if clock.hits(r, k))
        ticks.append((k, hitting))
        if hitting:
            sig_e, xd_e, held_e = sample_instant(fused, hitting, clock.to_time(k), xs, xds, hs,
                                                 hold_values(layout, vs), p, us)
            y_e = ca.vertcat(*[sig_e[sl.start: sl.stop] for sl in out_slices]) if out_slices else ca.SX.zeros(0, 1)
            outs = []
            for e in (y_e, xd_e, held_e):
                outs += [ca.jacobian(e, xs), ca.jacobian(e, xds), ca.jacobian(e, hs), ca.jacobian(e, vs),
                         ca.jacobian(e, us)]
            fn = ca.Function("sampled_data_event", [xs, xds, hs, vs, us], outs)
            vals = fn(xc0, xd0, held0, v0, ext0)
            ny = y_e.shape[0]
            shapes = [(ny, c) for c in (nx, nxd, nh, nv, nu)] + [(nxd, c) for c in (nx, nxd, nh, nv, nu)] + \
                     [(nh, c) for c in (nx, nxd, nh, nv, nu)]
            event_jacobians[(hitting, k)] = [_dense(m, r, c) for m, (r, c) in zip(vals, shapes)]

    # ---- which components of which copy reach the present
    copies = _Copies()
    copies.x[0] = set(range(nx))
    copies.v[0] = {i for i, d in enumerate(delays) if np.any(Bv[:, d.v] != 0)}
    for jacs in event_jacobians.values():
        for m in (jacs[3], jacs[8], jacs[13]):
            copies.v[0] |= {i for i, d in enumerate(delays) if np.any(m[:, d.v] != 0)}
    limit = max_copies if max_copies is not None else sum(d.ticks for d in delays)
    j = 0
    while True:
        _close(copies, j, delays, A, Bw, Bv, Cx, Cw, Cv)
        pending = [i for i in list(copies.s) + list(copies.x) if i > j and (copies.s.get(i) or copies.x.get(i))]
        if not pending:
            break
        j += 1
        if j > limit:
            raise DiagramError(
                "the delayed reads need an unbounded history (a delay inside a loop with continuous state)",
                block=delays[0].block if delays else flat.diagram.name,
                found=f"copies of the continuous state still needed {limit} ticks back",
                hint="such a loop is infinite-dimensional; approximate the delay (e.g. a Pade block) to linearise it",
            )
    depth = copies.depth()
    return _assemble(copies, depth, delays, A, Bw, Bv, Cx, Cw, Cv, event_jacobians, ticks, h, nx, nxd, nh, nu, nv,
                     len(flat.rates), clock.to_time(hyper) - clock.to_time(0), out_names, state_names_xc,
                     state_names_xd, held_names)


def _close(copies: _Copies, j: int, delays: list[_Delay], A: np.ndarray, Bw: np.ndarray, Bv: np.ndarray,
           Cx: np.ndarray, Cw: np.ndarray, Cv: np.ndarray) -> None:
    """Complete the needs of copy ``j`` and push its delayed reads to deeper copies."""
    xs = copies.x.setdefault(j, set())
    ss = copies.s.setdefault(j, set())
    vs = copies.v.setdefault(j, set())
    w = copies.w.get(j, False)
    changed = True
    while changed:
        changed = False
        rows_s = sorted(ss)
        rows_x = sorted(xs)
        new_x = {int(i) for i in np.nonzero(np.any(Cx[rows_s] != 0, axis=0))[0]} if rows_s else set()
        new_x |= {int(i) for i in np.nonzero(np.any(A[rows_x] != 0, axis=0))[0]} if rows_x else set()
        if not new_x <= xs:
            xs |= new_x
            changed = True
        w = w or bool(rows_s and np.any(Cw[rows_s] != 0)) or bool(rows_x and np.any(Bw[rows_x] != 0))
        for i, d in enumerate(delays):
            if i in vs:
                continue
            if (rows_s and np.any(Cv[rows_s, d.v] != 0)) or (rows_x and np.any(Bv[rows_x, d.v] != 0)):
                vs.add(i)
                changed = True
    copies.w[j] = w
    for i in sorted(vs):
        d = delays[i]
        copies.s.setdefault(j + d.ticks, set()).update(range(d.source.start, d.source.stop))


def _assemble(
    copies: _Copies, depth: int, delays: list[_Delay], A: np.ndarray, Bw: np.ndarray, Bv: np.ndarray, Cx: np.ndarray,
    Cw: np.ndarray, Cv: np.ndarray, event_jacobians: dict[Any, list[np.ndarray]], ticks: list[tuple[int, frozenset[int]]],
    h: float, nx: int, nxd: int, nh: int, nu: int, nv: int, n_rates: int, dt: float, out_names: list[str],
    state_names_xc: list[str], state_names_xd: list[str], held_names: list[str],
) -> DiscreteEquivalent:
    nw = nh + nu
    # kept components of each copy j >= 1 (a shift chain: kept[j] includes kept[j + 1])
    kept: dict[int, list[int]] = {}
    acc: set[int] = set()
    for j in range(depth, 0, -1):
        acc |= copies.x.get(j, set())
        kept[j] = sorted(acc)
    depth_w = max([j for j in range(1, depth + 1) if copies.w.get(j)] + ([1] if nh else [0]))
    # ---- the state z = [x0 | xd | w^1 .. w^Jw | x^1[kept] .. x^J[kept]]
    names: list[str] = list(state_names_xc) + list(state_names_xd)
    off = nx + nxd
    w_at: dict[int, slice] = {}
    input_names_w = held_names + [f"u[{i}]" for i in range(nu)]
    for j in range(1, depth_w + 1):
        w_at[j] = slice(off, off + nw)
        names += [n if j == 1 else f"{n}@-{j - 1}" for n in input_names_w[:nh]] + [f"u[{i}]@-{j}" for i in range(nu)]
        off += nw
    x_at: dict[int, list[int]] = {}
    for j in range(1, depth + 1):
        x_at[j] = list(range(off, off + len(kept[j])))
        names += [f"{state_names_xc[i]}@-{j}" for i in kept[j]]
        off += len(kept[j])
    nz = off
    n_zu = nz + nu

    # ---- one tick of the stacked copies: X = [x^0 (all) | x^j[needed] ...], inputs [w^0 | w^1.. | ...]
    needed = {0: list(range(nx))}
    for j in range(1, depth + 1):
        needed[j] = sorted(copies.x.get(j, set()))
    x_pos: dict[int, dict[int, int]] = {}
    nX = 0
    for j in range(depth + 1):
        x_pos[j] = {i: nX + k for k, i in enumerate(needed[j])}
        nX += len(needed[j])
    nW = (depth_w + 1) * nw  # w^0 .. w^Jw
    # signals of copy j as maps of [X | W]: computed from the deepest copy up
    sig_map: dict[int, np.ndarray] = {}
    v_map: dict[int, np.ndarray] = {}
    for j in range(depth + 1 + max((d.ticks for d in delays), default=0), -1, -1):
        V = np.zeros((nv, nX + nW))
        for i in copies.v.get(j, set()):
            d = delays[i]
            deeper = sig_map.get(j + d.ticks)
            if deeper is not None:
                V[d.v] = deeper[d.source]
        v_map[j] = V
        S = Cv @ V
        for i, col in x_pos.get(j, {}).items():
            S[:, col] += Cx[:, i]
        if j <= depth_w:
            S[:, nX + j * nw: nX + (j + 1) * nw] += Cw
        sig_map[j] = S
    Aaug = np.zeros((nX, nX + nW))
    for j in range(depth + 1):
        rows = needed[j]
        if not rows:
            continue
        block = Bv[rows] @ v_map[j]
        for i, col in x_pos[j].items():
            block[:, col] += A[rows, i]
        if j <= depth_w:
            block[:, nX + j * nw: nX + (j + 1) * nw] += Bw[rows]
        Aaug[[x_pos[j][i] for i in rows]] = block
    big = np.zeros((nX + nW, nX + nW))
    big[:nX] = Aaug
    flow = expm(big * h)
    phi0 = flow[:nx]  # x^0 after one tick, as a map of [X(0) | W]

    # selections from [z | u]
    def select_X() -> np.ndarray:
        S = np.zeros((nX, n_zu))
        for j in range(depth + 1):
            for i, col in x_pos[j].items():
                S[col, i if j == 0 else x_at[j][kept[j].index(i)]] = 1.0
        return S

    def select_w(j: int) -> np.ndarray:
        S = np.zeros((nw, n_zu))
        S[:, w_at[j]] = np.eye(nw)
        return S

    sel_X = select_X()
    sel_x0 = np.eye(nx, n_zu)
    sel_xd = np.zeros((nxd, n_zu))
    sel_xd[:, nx: nx + nxd] = np.eye(nxd)
    sel_u = np.zeros((nu, n_zu))
    sel_u[:, nz:] = np.eye(nu)
    sel_pre_held = select_w(1)[:nh] if nh else np.zeros((0, n_zu))

    acc_map = np.eye(nz, n_zu)  # z_k as a map of [z_0 | u]
    outputs: list[np.ndarray] = []
    out_labels: list[str] = []
    hit_index = 0
    for k, hitting in ticks:
        # W for the interval: w^0 = [held after the event | u], w^j from the state
        W0_without_event = np.vstack([sel_pre_held, sel_u])
        if hitting:
            jac = event_jacobians[(hitting, k)]
            # delayed reads at the tick: copy-0 reads at tau = 0 from the copies' states
            X0_and_W = np.vstack([sel_X] + [np.zeros((nw, n_zu))] + [select_w(j) for j in range(1, depth_w + 1)])
            v_at_tick = v_map[0] @ X0_and_W
            pieces = (sel_x0, sel_xd, sel_pre_held, v_at_tick, sel_u)
            y_map = sum(m @ s for m, s in zip(jac[0:5], pieces))
            xd_next = sum(m @ s for m, s in zip(jac[5:10], pieces))
            held_next = sum(m @ s for m, s in zip(jac[10:15], pieces))
            outputs.append(y_map @ np.vstack([acc_map, sel_u]))
            out_labels += [f"{n}@{hit_index}" for n in out_names] if n_rates > 1 else list(out_names)
            hit_index += 1
            W0 = np.vstack([held_next, sel_u]) if nh else sel_u
        else:
            xd_next = sel_xd
            W0 = W0_without_event
        interval_in = np.vstack([sel_X, W0] + [select_w(j) for j in range(1, depth_w + 1)])
        x0_next = phi0 @ interval_in
        step = np.zeros((nz, n_zu))
        step[:nx] = x0_next
        step[nx: nx + nxd] = xd_next
        if depth_w:
            step[w_at[1]] = W0
            for j in range(2, depth_w + 1):
                step[w_at[j]] = select_w(j - 1)
        for j in range(1, depth + 1):
            for pos, i in zip(x_at[j], kept[j]):
                if j == 1:
                    step[pos] = sel_x0[i]
                else:
                    step[pos] = np.zeros(n_zu)
                    step[pos, x_at[j - 1][kept[j - 1].index(i)]] = 1.0
        # compose: z_{k+1} = step @ [z_k | u], z_k = acc_map @ [z_0 | u]
        lift = np.vstack([acc_map, sel_u])
        acc_map = step @ lift
    a_full, b_full = acc_map[:, :nz], acc_map[:, nz:]
    c_full = np.vstack(outputs)[:, :nz] if outputs else np.zeros((0, nz))
    d_full = np.vstack(outputs)[:, nz:] if outputs else np.zeros((0, nu))
    keep = _influencing(a_full, c_full, nx + nxd)
    return DiscreteEquivalent(
        a_full[np.ix_(keep, keep)], b_full[keep], c_full[:, keep], d_full, dt,
        [n for n, k in zip(names, keep) if k], out_labels,
    )


def _influencing(a: np.ndarray, c: np.ndarray, n_physical: int) -> np.ndarray:
    """States to keep: the physical ones, and every other state that reaches an output or a kept state."""
    n = a.shape[0]
    keep = np.zeros(n, dtype=bool)
    keep[:n_physical] = True
    keep |= np.any(c != 0, axis=0)
    while True:
        grown = keep | np.any(a[keep] != 0, axis=0)
        if np.array_equal(grown, keep):
            return keep
        keep = grown
