"""The model-specific C of an FMU: CasADi-generated equations and the model tables.

Two files per export, on top of the shared C in ``blockrc/fmi/export/c/``:

* ``model_equations.c`` -- :class:`casadi.CodeGenerator` output for the fused
  functions of the diagram (``signals``, ``ode``, one ``event`` per set of rates
  that hit together, optionally ``signal_rates``), all with dense outputs;
* ``model.c`` -- the ``brc_model`` object of ``c/brc_model.h``: sizes, start
  values, the tick clock, the delayed reads with their initial history, the
  solver defaults and the variable table.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import gcd
from typing import Any, Optional

import casadi as ca
import numpy as np

from ...errors import FmuError
from ...framework.flat import FlatSystem
from ...framework.layout import Layout
from ...simulation.evaluation import FusedSystem, NumericSystem
from ...simulation.history import HistoryTrack, fit_matrix, unit_nodes
from .variables import KIND_CODES, FmuVariables

#: Largest number of sample instants enumerated to find the rate combinations.
MAX_ENUMERATED_HITS = 2_000_000
#: Limits of the C run-time (stack buffers in brc_engine.c).
MAX_NODES = 64
MAX_DELAYED_VALUES = 64 * 64


@dataclass(frozen=True)
class SolverSettings:
    """The embedded co-simulation solver.

    Parameters
    ----------
    method : {"dopri5", "rk4"}
        Dormand-Prince 5(4) with error control (default), or classical RK4 with a
        fixed step (``fixed_step_s``).
    rtol, atol : float
        Tolerances of DOPRI5 (an importer's ``tolerance`` overrides them with
        ``rtol = tolerance, atol = tolerance / 100``).
    fixed_step_s : float
        Largest RK4 step [s] (the step divides each interval evenly).
    """

    method: str = "dopri5"
    rtol: float = 1e-10
    atol: float = 1e-12
    fixed_step_s: float = 1e-3


@dataclass(frozen=True)
class StartValues:
    """Start values of the flat run-time vectors (defaults of the blocks)."""

    xc: np.ndarray
    xd: np.ndarray
    held: np.ndarray
    p: np.ndarray


def start_values(flat: FlatSystem, layout: Layout) -> StartValues:
    """The blocks' default states and parameters, and the held outputs before the
    first hit (``g(t0, x0, 0)``: inputs taken as zero, docs/semantics.md S4)."""
    leaves = flat.leaves
    xc = np.concatenate([leaf.block.initial_continuous_state.reshape(-1) for leaf in leaves] + [np.zeros(0)])
    xd = np.concatenate([leaf.block.initial_discrete_state.reshape(-1) for leaf in leaves] + [np.zeros(0)])
    p = np.concatenate([layout.pack_params(leaf.index, leaf.block.parameters) for leaf in leaves] + [np.zeros(0)])
    held = np.zeros(layout.n_held)
    if layout.n_held:
        numeric = NumericSystem(flat, layout)
        for leaf in leaves:
            if not leaf.is_periodic:
                continue
            u = [np.zeros(w) for w in leaf.input_widths] + [
                np.zeros(leaf.input_widths[d.port_index]) for d in leaf.block.delayed_inputs
            ]
            for j, sid in enumerate(leaf.output_signals):
                held[layout.held[sid]] = numeric.leaves[leaf.index].output(
                    j, 0.0, np.zeros(0), xd[layout.xd[leaf.index]], u, p[layout.params[leaf.index]]
                )
    return StartValues(xc.astype(float), xd.astype(float), held, p.astype(float))


def initial_history(layout: Layout, max_interval: float, t0: float = 0.0) -> list[list[np.ndarray]]:
    """Pieces ``[a, b, coefficients]`` of each delayed read before ``t0``, cut like
    the scheduler cuts them (at its breakpoints, at most ``max_interval`` long)."""
    out = []
    for slot in layout.delays:
        tau = slot.spec.delay_s
        track = HistoryTrack(slot.width, layout.nodes, slot.spec.initial_history)
        a0 = t0 - tau
        cuts = sorted({a0, t0, *[b for b in slot.spec.history_breakpoints if a0 < b < t0]})
        edges = [cuts[0]]
        for b in cuts[1:]:
            n = max(1, int(np.ceil((b - edges[-1]) / max_interval - 1e-9)))
            start = edges[-1]
            edges += [start + (b - start) * (k + 1) / n for k in range(n)]
        for a, b in zip(edges[:-1], edges[1:]):
            track.add_initial(a, b)
        out.append([np.concatenate(([a, b], coefs.T.reshape(-1))) for a, b, coefs in track.pieces])
    return out


def rate_combinations(flat: FlatSystem) -> list[frozenset[int]]:
    """Every set of rates that hit at one tick (over one hyperperiod)."""
    clock = flat.clock
    n = len(flat.rates)
    if not n:
        return []
    periods = [int(r.period / clock.tick) for r in flat.rates]
    offsets = [int(r.offset / clock.tick) for r in flat.rates]
    hyper = 1
    for p in periods:
        hyper = hyper // gcd(hyper, p) * p
    end = max(offsets) + hyper
    if sum(end // p + 1 for p in periods) > MAX_ENUMERATED_HITS:
        raise FmuError(
            "the sample rates have too long a common period to enumerate their combinations",
            found=f"hyperperiod of {hyper} ticks", hint="use commensurate sample times",
        )
    masks: dict[int, set[int]] = {}
    for r, (p, o) in enumerate(zip(periods, offsets)):
        for tick in range(o, end + 1, p):
            masks.setdefault(tick, set()).add(r)
    return sorted({frozenset(s) for s in masks.values()}, key=lambda s: (len(s), sorted(s)))


def _dense(fn: ca.Function, name: str) -> ca.Function:
    ins = fn.sx_in()
    outs = [ca.densify(o) for o in fn.call(ins)]
    return ca.Function(name, ins, outs, fn.name_in(), fn.name_out())


def _signal_rates(fused: FusedSystem, name: str) -> ca.Function:
    """d/dt of every signal: dy/dt = dy/dt|explicit + dy/dxc xdot + dy/dext ext_rate."""
    t, xc, held, hist, p, ext = fused.signals_fn.sx_in()
    rate = ca.SX.sym("ext_rate", ext.numel())
    y = fused.signals_fn(t, xc, held, hist, p, ext)
    xdot = fused.ode_fn(t, xc, held, hist, p, ext)
    dy = ca.jtimes(y, t, ca.SX.ones(1, 1))
    if xc.numel():
        dy += ca.jtimes(y, xc, xdot)
    if ext.numel():
        dy += ca.jtimes(y, ext, rate)
    return ca.Function(name, [t, xc, held, hist, p, ext, rate], [ca.densify(dy)],
                       ["t", "xc", "held", "hist", "p", "ext", "ext_rate"], ["signal_rates"])


@dataclass
class GeneratedModel:
    """The two generated C files and what went into them."""

    equations_c: str
    model_c: str
    rate_sets: list[frozenset[int]]
    n_delays: int
    eager_events: bool


def generate(
    identifier: str,
    token: str,
    flat: FlatSystem,
    layout: Layout,
    fused: FusedSystem,
    variables: FmuVariables,
    values: StartValues,
    solver: SolverSettings,
    max_interval: float,
    with_signal_rates: bool,
) -> GeneratedModel:
    """Generate ``model_equations.c`` and ``model.c`` for one export."""
    if layout.nodes > MAX_NODES:
        raise FmuError("too many Chebyshev nodes for the C run-time", expected=f"nodes <= {MAX_NODES}",
                       found=layout.nodes)
    for slot in layout.delays:
        if slot.width * layout.nodes > MAX_DELAYED_VALUES:
            raise FmuError("a delayed signal is too wide for the C run-time", block=flat.leaves[slot.leaf].path,
                           expected=f"width * nodes <= {MAX_DELAYED_VALUES}", found=slot.width * layout.nodes)
    prefix = f"brc_{identifier}"
    rate_sets = rate_combinations(flat)
    fns = {"signals": _dense(fused.signals_fn, f"{prefix}_signals"), "ode": _dense(fused.ode_fn, f"{prefix}_ode")}
    for k, rates in enumerate(rate_sets):
        fns[f"event{k}"] = _dense(fused.event_fn(rates), f"{prefix}_event{k}")
    if with_signal_rates:
        fns["signal_rates"] = _signal_rates(fused, f"{prefix}_signal_rates")
    cg = ca.CodeGenerator("model_equations.c", {"with_header": False, "casadi_int": "long long int",
                                                "casadi_real": "double", "prefix": f"{prefix}_"})
    for fn in fns.values():
        cg.add(fn)
    equations = cg.dump()
    history = initial_history(layout, max_interval)
    model_c = _model_c(identifier, token, flat, layout, fns, rate_sets, variables, values, solver, max_interval,
                       history)
    return GeneratedModel(equations, model_c, rate_sets, len(layout.delays), not events_read_inputs(fns, rate_sets))


# ---------------------------------------------------------------- model.c
def _num(x: float) -> str:
    if not np.isfinite(x):
        raise FmuError("a start value is not finite", found=x)
    s = repr(float(x))
    return s if any(c in s for c in ".en") else s + ".0"


def _array(ctype: str, name: str, values: Any) -> str:
    vals = list(values)
    body = ", ".join(_num(v) if ctype == "double" else str(int(v)) for v in vals) or "0"
    return f"static const {ctype} {name}[] = {{{body}}};\n"


def _model_c(
    identifier: str, token: str, flat: FlatSystem, layout: Layout, fns: dict[str, ca.Function],
    rate_sets: list[frozenset[int]], variables: FmuVariables, values: StartValues, solver: SolverSettings,
    max_interval: float, history: list[list[np.ndarray]],
) -> str:
    lines = [
        f"/* model.c -- generated by blockrc for {identifier}: the tables of brc_model.h. */",
        '#include "brc_model.h"',
        "",
    ]
    for fn in fns.values():
        n = fn.name()
        lines.append(f"extern int {n}(const double **arg, double **res, long long *iw, double *w, int mem);")
        lines.append(f"extern int {n}_work(long long *sz_arg, long long *sz_res, long long *sz_iw, long long *sz_w);")
    lines.append("")
    out = "\n".join(lines) + "\n"
    out += _array("double", "xc0", values.xc)
    out += _array("double", "xd0", values.xd)
    out += _array("double", "held0", values.held)
    out += _array("double", "p0", values.p)
    out += _array("double", "ext0", np.zeros(layout.n_external))
    clock = flat.clock
    periods = [int(r.period / clock.tick) for r in flat.rates]
    offsets = [int(r.offset / clock.tick) for r in flat.rates]
    out += _array("long long", "period_ticks", periods)
    out += _array("long long", "offset_ticks", offsets)
    masks = [sum(1 << r for r in s) for s in rate_sets]
    out += f"static const unsigned long long event_masks[] = {{{', '.join(f'{m}ULL' for m in masks) or '0'}}};\n"
    ev = [fns[f"event{k}"].name() for k in range(len(rate_sets))]
    out += "static const BrcFunction events[] = {" + (", ".join(f"{{{n}, {n}_work}}" for n in ev) or "{0, 0}") + "};\n"
    delay_rows = []
    for d, (slot, pieces) in enumerate(zip(layout.delays, history)):
        sid = flat.leaves[slot.leaf].input_signals[slot.spec.port_index]
        out += _array("double", f"history{d}", np.concatenate(pieces) if pieces else [])
        delay_rows.append(
            f"{{{_num(slot.spec.delay_s)}, {slot.width}, {layout.signal[sid].start}, {slot.history.start}, "
            f"{len(pieces)}, history{d}}}"
        )
    out += "static const BrcDelay delays[] = {" + (", ".join(delay_rows) or "{0.0, 0, 0, 0, 0, 0}") + "};\n"
    k = layout.nodes
    out += _array("double", "unit_nodes", unit_nodes(k))
    out += _array("double", "fit", fit_matrix(k).reshape(-1))
    var_rows = ", ".join(f"{{{KIND_CODES[v.kind]}, {v.index}}}" for v in variables.variables)
    out += f"static const BrcVariable vars[] = {{{var_rows}}};\n"
    rates_fn = fns.get("signal_rates")
    if rates_fn is not None:
        out += f"static const BrcFunction signal_rates = {{{rates_fn.name()}, {rates_fn.name()}_work}};\n"
    tick = clock.tick
    if tick.numerator * max([1] + periods + offsets) > 2**53:
        raise FmuError("the tick clock does not fit in doubles", found=str(tick))
    method = {"dopri5": 0, "rk4": 1}[solver.method]
    out += f"""
const BrcModel brc_model = {{
    .identifier = "{identifier}",
    .token = "{token}",
    .n_xc = {layout.nx}, .n_xd = {layout.n_xd}, .n_held = {layout.n_held}, .n_hist = {layout.n_history},
    .n_p = {layout.n_params}, .n_ext = {layout.n_external}, .n_sig = {layout.n_signals},
    .xc0 = xc0, .xd0 = xd0, .held0 = held0, .p0 = p0, .ext0 = ext0,
    .signals = {{{fns['signals'].name()}, {fns['signals'].name()}_work}},
    .ode = {{{fns['ode'].name()}, {fns['ode'].name()}_work}},
    .signal_rates = {'&signal_rates' if rates_fn is not None else '0'},
    .n_rates = {len(flat.rates)}, .tick_num = {tick.numerator}LL, .tick_den = {tick.denominator}LL,
    .period_ticks = period_ticks, .offset_ticks = offset_ticks,
    .n_events = {len(rate_sets)}, .event_masks = event_masks, .events = events,
    .n_delays = {len(layout.delays)}, .delays = delays,
    .nodes = {k}, .unit_nodes = unit_nodes, .fit_matrix = fit, .max_interval = {_num(max_interval)},
    .eager_events = {0 if events_read_inputs(fns, rate_sets) else 1},
    .solver = {method}, .rtol = {_num(solver.rtol)}, .atol = {_num(solver.atol)},
    .fixed_step = {_num(solver.fixed_step_s)},
    .n_vars = {len(variables.variables)}, .vars = vars,
}};
"""
    return out


def events_read_inputs(fns: dict[str, ca.Function], rate_sets: list[frozenset[int]]) -> bool:
    """Whether any event's discrete update or new held outputs depend on the inputs."""
    for k in range(len(rate_sets)):
        fn = fns[f"event{k}"]
        ins = fn.sx_in()
        ext = ins[6]
        if not ext.numel():
            return False
        _, xd_next, held_next = fn.call(ins)
        for out in (xd_next, held_next):
            if out.numel() and ca.jacobian_sparsity(out, ext).nnz():
                return True
    return False


def dependencies(
    fused: FusedSystem, layout: Layout, variables: FmuVariables, with_states: bool
) -> dict[int, list[int]]:
    """Value references each output / derivative depends on (from CasADi sparsity).

    Outputs depend on inputs (and, in model exchange, on states); derivatives on
    states and inputs. Parameters and the discrete part are not listed (FMI
    dependencies are on inputs and states at run time).
    """
    t, xc, held, hist, p, ext = fused.signals_fn.sx_in()
    sig = fused.signals_fn(t, xc, held, hist, p, ext)
    xdot = fused.ode_fn(t, xc, held, hist, p, ext)
    inputs = variables.of_kind("input")
    states = variables.of_kind("state") if with_states else []
    known = ca.vertcat(ext, xc)

    def sparsity(expr: Any) -> Any:
        return ca.jacobian_sparsity(expr, known) if known.numel() and expr.numel() else None

    js, jd = sparsity(sig), sparsity(xdot)
    columns = {v.value_reference: v.index for v in inputs}
    columns.update({v.value_reference: layout.n_external + v.index for v in states})
    out: dict[int, list[int]] = {}
    for v in variables.variables:
        pattern: Optional[Any] = js if v.kind == "output" else jd if v.kind == "derivative" else None
        if v.kind not in ("output", "derivative"):
            continue
        deps = []
        if pattern is not None:
            row = v.index
            for vr, col in columns.items():
                if pattern.has_nz(row, col):
                    deps.append(vr)
        out[v.value_reference] = sorted(deps)
    return out
