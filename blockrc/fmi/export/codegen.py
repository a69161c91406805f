"""The model-specific C of an FMU: CasADi-generated equations and the model tables.

Two files per export, on top of the shared C in ``blockrc/fmi/export/c/``:

* ``model_equations.c`` -- :class:`casadi.CodeGenerator` output for the fused
  functions of the diagram (``signals``, ``ode``, ``directional``, ``adjoint``,
  one ``event`` per set of rates that hit together, optionally
  ``signal_rates``; with state or time events ``indicators``, ``witness``,
  ``action`` and ``next_time``), all with dense outputs and all ``static``
  (``CASADI_SYMBOL_EXPORT``);
* ``model.c`` -- the ``brc_model`` object of ``c/brc_model.h``: sizes, start
  values, the tick clock, the delayed reads with their initial history, the
  witnesses and time events, the solver defaults, the scheduler's constants
  and the variable table.

Both are wrapped in ``#ifdef BRC_UNITY_BUILD``: they are compiled through
``fmu.c`` only.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from math import gcd
from typing import Any, Optional

import casadi as ca
import numpy as np

from ...errors import FmuError
from ...framework.flat import FlatSystem
from ...framework.layout import Layout
from ...framework.events import Direction
from ...simulation.evaluation import FusedSystem, NumericSystem
from ...simulation.history import fit_matrix, unit_nodes
from ...simulation.options import SimulationOptions
from ...simulation.start_up import INSTANT_TOLERANCE, default_values, held_vector, initial_history
from ...simulation.zero_crossing import LOCATE_ITERATIONS
from .continuous import ARGUMENT_NAMES, ContinuousPart, continuous_part
from .variables import KIND_CODES, FmuVariables

#: Largest number of sample instants enumerated to find the rate combinations.
MAX_ENUMERATED_HITS = 2_000_000
#: Limits of the C run-time (stack buffers in brc_engine.c).
MAX_NODES = 64
MAX_DELAYED_VALUES = 64 * 64
#: A guard element's watched directions, as ``c/brc_model.h`` codes them.
WATCH_CODES = {Direction.RISING: 1, Direction.FALLING: -1, Direction.BOTH: 0}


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
    first hit, as a native run starts (:mod:`blockrc.simulation.start_up`)."""
    xc, xd, p = default_values(flat, layout)
    held = held_vector(NumericSystem(flat, layout), layout, 0.0, xd, p) if layout.n_held else np.zeros(0)
    return StartValues(xc, xd, held, p)


def initial_history_pieces(layout: Layout, max_interval: float, t0: float = 0.0) -> list[list[np.ndarray]]:
    """Pieces ``[a, b, coefficients]`` of each delayed read before ``t0``, cut as a
    native run cuts them (:func:`blockrc.simulation.start_up.initial_history`)."""
    tracks, _ = initial_history(layout, t0, max_interval)
    return [[track.parameter_vector(a) for a in track.starts] for track in tracks]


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


def _function(name: str, part: ContinuousPart, extra: list[tuple[str, Any]], outs: list[tuple[str, Any]]) -> ca.Function:
    """A dense CasADi function of ``(t, xc, xd, held, hist, p, ext, *extra)``."""
    return ca.Function(name, part.arguments + [sym for _, sym in extra], [ca.densify(e) for _, e in outs],
                       [*ARGUMENT_NAMES, *[n for n, _ in extra]], [n for n, _ in outs])


def _product(y: Any, x: Any, v: Any, transpose: bool = False) -> Any:
    """``J v`` (or ``J^T v``) of ``y`` with respect to ``x``, zero when either is empty."""
    rows = x.numel() if transpose else y.numel()
    if not (x.numel() and y.numel()):
        return ca.SX.zeros(rows, 1)
    return ca.jtimes(y, x, v, transpose)


def continuous_functions(part: ContinuousPart, prefix: str, with_signal_rates: bool) -> dict[str, ca.Function]:
    """``signals``, ``ode``, ``directional``, ``adjoint`` (and ``signal_rates``) of the continuous part.

    ``directional(..., dxc, dext) -> (dsignals, dxdot)`` is the Jacobian of
    (signals, xdot) with respect to (xc, ext) times the seed (forward mode);
    ``adjoint(..., bsignals, bxdot) -> (bxc, bext)`` its transpose times the seed
    (reverse mode).
    """
    y = ca.vertcat(part.signals, part.xdot)
    known = ca.vertcat(part.xc, part.ext)
    dxc, dext = ca.SX.sym("dxc", part.xc.numel()), ca.SX.sym("dext", part.ext.numel())
    bsig, bxdot = ca.SX.sym("bsignals", part.signals.numel()), ca.SX.sym("bxdot", part.xdot.numel())
    dy = _product(y, known, ca.vertcat(dxc, dext))
    bk = _product(y, known, ca.vertcat(bsig, bxdot), transpose=True)
    n_sig, n_xc = part.signals.numel(), part.xc.numel()
    fns = {
        "signals": _function(f"{prefix}_signals", part, [], [("signals", part.signals)]),
        "ode": _function(f"{prefix}_ode", part, [], [("xdot", part.xdot)]),
        "directional": _function(f"{prefix}_directional", part, [("dxc", dxc), ("dext", dext)],
                                 [("dsignals", dy[:n_sig]), ("dxdot", dy[n_sig:])]),
        "adjoint": _function(f"{prefix}_adjoint", part, [("bsignals", bsig), ("bxdot", bxdot)],
                             [("bxc", bk[:n_xc]), ("bext", bk[n_xc:])]),
    }
    if with_signal_rates:  # dy/dt = dy/dt|explicit + dy/dxc xdot + dy/dext ext_rate
        rate = ca.SX.sym("ext_rate", part.ext.numel())
        dsig = ca.jtimes(part.signals, part.t, ca.SX.ones(1, 1)) if part.signals.numel() else ca.SX.zeros(0, 1)
        dsig += _product(part.signals, part.xc, part.xdot) + _product(part.signals, part.ext, rate)
        fns["signal_rates"] = _function(f"{prefix}_signal_rates", part, [("ext_rate", rate)],
                                        [("signal_rates", dsig)])
    return fns


def event_functions(fused: FusedSystem, prefix: str) -> dict[str, ca.Function]:
    """``indicators``, ``witness``, ``action`` and ``next_time`` of the state and time events.

    From :meth:`FusedSystem.event_functions`, all of ``(t, xc, xd, held, hist, p,
    ext)`` (``action`` also of ``fired`` and ``timed``): ``indicators -> z`` (the
    guard values, the FMI event indicators), ``witness -> (z, z_rate)``, ``action
    -> (xc_next, xd_next)``, ``next_time -> times``.
    """
    witness, action, next_time = fused.event_functions()

    def pick(fn: ca.Function, name: str, outputs: list[int]) -> ca.Function:
        ins = fn.sx_in()
        outs = fn.call(ins)
        return ca.Function(f"{prefix}_{name}", ins, [ca.densify(outs[k]) for k in outputs], fn.name_in(),
                           [fn.name_out(k) for k in outputs])

    return {
        "indicators": pick(witness, "indicators", [0]),
        "witness": pick(witness, "witness", [0, 1]),
        "action": pick(action, "action", [1, 2]),
        "next_time": pick(next_time, "next_time", [0]),
    }


@dataclass
class GeneratedModel:
    """The two generated C files and what went into them."""

    equations_c: str
    model_c: str
    rate_sets: list[frozenset[int]]
    n_delays: int
    eager_events: bool


#: A top-level CasADi helper defined without ``static`` (``casadi_real casadi_sq(casadi_real x) ...``).
_EXTERN_HELPER = re.compile(r"^((?:const )?(?:casadi_real|casadi_int|int|void)\*? casadi_\w+\()", re.MULTILINE)


def _all_static(code: str) -> str:
    """CasADi's C with every function ``static``: the exported ones through
    ``CASADI_SYMBOL_EXPORT``, the helpers it writes without a storage class here."""
    return "#define CASADI_SYMBOL_EXPORT static\n" + _EXTERN_HELPER.sub(r"static \1", code)


def _unity_only(text: str, name: str, what: str) -> str:
    return (f"/* {name} -- {what}\n * Compiled only as part of fmu.c (on its own this file is empty). */\n"
            f"#ifdef BRC_UNITY_BUILD\n{text.rstrip()}\n#endif /* BRC_UNITY_BUILD */\n")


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
    interfaces: tuple[str, ...],
    options: Optional[SimulationOptions] = None,
) -> GeneratedModel:
    """Generate ``model_equations.c`` and ``model.c`` for one export (``interfaces``: "me", "cs").

    ``options`` supplies the scheduler's event constants (``event_tol_s``,
    ``max_event_iterations``, ``zeno_gap_s``, ``zeno_events``; default
    :class:`~blockrc.simulation.options.SimulationOptions`), written into ``model.c``.
    """
    if layout.nodes > MAX_NODES:
        raise FmuError("too many Chebyshev nodes for the C run-time", expected=f"nodes <= {MAX_NODES}",
                       found=layout.nodes)
    for slot in layout.delays:
        if slot.width * layout.nodes > MAX_DELAYED_VALUES:
            raise FmuError("a delayed signal is too wide for the C run-time", block=flat.leaves[slot.leaf].path,
                           expected=f"width * nodes <= {MAX_DELAYED_VALUES}", found=slot.width * layout.nodes)
    prefix = f"brc_{identifier}"
    rate_sets = rate_combinations(flat)
    fns = continuous_functions(continuous_part(fused), prefix, with_signal_rates)
    for k, rates in enumerate(rate_sets):
        fns[f"event{k}"] = _dense(fused.event_fn(rates), f"{prefix}_event{k}")
    if fused.has_events:
        fns.update(event_functions(fused, prefix))
    cg = ca.CodeGenerator("model_equations.c", {"with_header": False, "casadi_int": "long long int",
                                                "casadi_real": "double", "prefix": f"{prefix}_"})
    for fn in fns.values():
        cg.add(fn)
    equations = _unity_only(_all_static(cg.dump()),
        "model_equations.c", f"CasADi's C code of the equations of {identifier}, all static.")
    history = initial_history_pieces(layout, max_interval)
    eager = not events_read_inputs(fns, rate_sets)
    model_c = _model_c(identifier, token, flat, layout, fns, rate_sets, variables, values, solver, max_interval,
                       history, eager, interfaces, options or SimulationOptions())
    return GeneratedModel(equations, model_c, rate_sets, len(layout.delays), eager)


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


def _c_string(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _bound(x: Optional[float], default: str) -> str:
    return default if x is None or not np.isfinite(x) else _num(x)


def _fn(fn: ca.Function) -> str:
    return f"{{{fn.name()}, {fn.name()}_work}}"


def _model_c(
    identifier: str, token: str, flat: FlatSystem, layout: Layout, fns: dict[str, ca.Function],
    rate_sets: list[frozenset[int]], variables: FmuVariables, values: StartValues, solver: SolverSettings,
    max_interval: float, history: list[list[np.ndarray]], eager: bool, interfaces: tuple[str, ...],
    options: SimulationOptions,
) -> str:
    out = '#include <float.h>\n#include "brc_model.h"\n\n'
    out += _array("double", "xc0", values.xc)
    out += _array("double", "xd0", values.xd)
    out += _array("double", "held0", values.held)
    out += _array("double", "p0", values.p)
    out += _array("double", "ext0", np.zeros(layout.n_external))
    out += _array("double", "xc_nominal", variables.state_nominals(layout.nx))
    clock = flat.clock
    periods = [int(r.period / clock.tick) for r in flat.rates]
    offsets = [int(r.offset / clock.tick) for r in flat.rates]
    out += _array("long long", "period_ticks", periods)
    out += _array("long long", "offset_ticks", offsets)
    masks = [sum(1 << r for r in s) for s in rate_sets]
    out += f"static const unsigned long long event_masks[] = {{{', '.join(f'{m}ULL' for m in masks) or '0'}}};\n"
    ev = [_fn(fns[f"event{k}"]) for k in range(len(rate_sets))]
    out += "static const BrcFunction events[] = {" + (", ".join(ev) or "{0, 0}") + "};\n"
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
    positions, rows, offset = [], [], 0
    for v in variables.variables:
        positions += list(v.indices)
        q = v.quantity
        rows.append(f"    {{{_c_string(v.name)}, {KIND_CODES[v.kind]}, {v.size}, var_index + {offset}, "
                    f"{_bound(q.min, '-DBL_MAX')}, {_bound(q.max, 'DBL_MAX')}}}")
        offset += v.size
    out += _array("int", "var_index", positions)
    out += "static const BrcVariable vars[] = {\n" + ",\n".join(rows) + "\n};\n"
    rates_fn = fns.get("signal_rates")
    if rates_fn is not None:
        out += f"static const BrcFunction signal_rates = {_fn(rates_fn)};\n"
    out += _events_c(flat, layout, fns)
    tick = clock.tick
    if tick.numerator * max([1] + periods + offsets) > 2**53:
        raise FmuError("the tick clock does not fit in doubles", found=str(tick))
    method = {"dopri5": 0, "rk4": 1}[solver.method]
    kinds = " | ".join({"me": "BRC_MODEL_EXCHANGE", "cs": "BRC_CO_SIMULATION"}[i] for i in interfaces)
    out += f"""
static const BrcModel brc_model = {{
    .identifier = "{identifier}",
    .token = "{token}",
    .interfaces = {kinds},
    .n_xc = {layout.nx}, .n_xd = {layout.n_xd}, .n_held = {layout.n_held}, .n_hist = {layout.n_history},
    .n_p = {layout.n_params}, .n_ext = {layout.n_external}, .n_sig = {layout.n_signals},
    .xc0 = xc0, .xd0 = xd0, .held0 = held0, .p0 = p0, .ext0 = ext0, .xc_nominal = xc_nominal,
    .signals = {_fn(fns['signals'])},
    .ode = {_fn(fns['ode'])},
    .signal_rates = {'&signal_rates' if rates_fn is not None else '0'},
    .directional = {_fn(fns['directional'])},
    .adjoint = {_fn(fns['adjoint'])},
    .n_indicators = {layout.n_witness}, .indicators = {_ref(fns, 'indicators')}, .witness = {_ref(fns, 'witness')},
    .watch = watch, .indicator_names = indicator_names,
    .n_time_events = {layout.n_time_events}, .next_time = {_ref(fns, 'next_time')},
    .time_event_names = time_event_names, .action = {_ref(fns, 'action')},
    .time_tol = {_num(INSTANT_TOLERANCE)}, .event_tol = {_num(options.event_tol_s)},
    .max_locate_iterations = {LOCATE_ITERATIONS}, .max_event_iterations = {options.max_event_iterations},
    .zeno_gap = {_num(options.zeno_gap_s)}, .zeno_events = {options.zeno_events},
    .n_rates = {len(flat.rates)}, .tick_num = {tick.numerator}LL, .tick_den = {tick.denominator}LL,
    .period_ticks = period_ticks, .offset_ticks = offset_ticks,
    .n_events = {len(rate_sets)}, .event_masks = event_masks, .events = events,
    .n_delays = {len(layout.delays)}, .delays = delays,
    .nodes = {k}, .unit_nodes = unit_nodes, .fit_matrix = fit, .max_interval = {_num(max_interval)},
    .eager_events = {1 if eager else 0},
    .solver = {method}, .rtol = {_num(solver.rtol)}, .atol = {_num(solver.atol)},
    .fixed_step = {_num(solver.fixed_step_s)},
    .n_vars = {len(variables.variables)}, .vars = vars,
}};
"""
    return _unity_only(out, "model.c", f"generated by blockrc for {identifier}: the tables of brc_model.h.")


def _ref(fns: dict[str, ca.Function], name: str) -> str:
    return f"&{name}_fn" if name in fns else "0"


def _events_c(flat: FlatSystem, layout: Layout, fns: dict[str, ca.Function]) -> str:
    """The tables of the state and time events: directions, names, functions."""
    watch, names = [], []
    for slot in layout.witnesses:
        width = slot.elements.stop - slot.elements.start
        label = f"{flat.leaves[slot.leaf].path}:{slot.spec.name}"
        watch += [WATCH_CODES[Direction(slot.spec.direction)]] * width
        names += [label if width == 1 else f"{label}[{i + 1}]" for i in range(width)]
    timed = [f"{flat.leaves[slot.leaf].path}:{slot.spec.name}" for slot in layout.time_events]
    out = f"static const signed char watch[] = {{{', '.join(map(str, watch)) or '0'}}};\n"
    out += "static const char *const indicator_names[] = {" + (", ".join(map(_c_string, names)) or "0") + "};\n"
    out += "static const char *const time_event_names[] = {" + (", ".join(map(_c_string, timed)) or "0") + "};\n"
    for name in ("indicators", "witness", "action", "next_time"):
        if name in fns:
            out += f"static const BrcFunction {name}_fn = {_fn(fns[name])};\n"
    return out


def events_read_inputs(fns: dict[str, ca.Function], rate_sets: list[frozenset[int]]) -> bool:
    """Whether any event's discrete update, new held outputs, reset or announced time
    depends on the inputs."""
    # (function, its outputs that are state): the signals at a sample hit are not
    candidates = [(fns[f"event{k}"], slice(1, None)) for k in range(len(rate_sets))]
    candidates += [(fns[name], slice(None)) for name in ("action", "next_time") if name in fns]
    for fn, state_outputs in candidates:
        ins = fn.sx_in()
        ext = ins[6]
        if not ext.numel():
            return False
        for out in fn.call(ins)[state_outputs]:
            if out.numel() and ca.jacobian_sparsity(out, ext).nnz():
                return True
    return False


def dependencies(fused: FusedSystem, layout: Layout, variables: FmuVariables, with_states: bool) -> dict[int, list[int]]:
    """Value references each output / derivative depends on (from CasADi sparsity).

    Outputs depend on inputs (and, in model exchange, on states); derivatives on
    states and inputs. Parameters and the discrete part are not listed (FMI
    dependencies are on inputs and states at run time). An array depends on a
    variable if any of its elements depends on any element of that variable.
    """
    part = continuous_part(fused)
    known = ca.vertcat(part.ext, part.xc)

    def sparsity(expr: Any) -> Any:
        return ca.jacobian_sparsity(expr, known) if known.numel() and expr.numel() else None

    js, jd = sparsity(part.signals), sparsity(part.xdot)
    columns = {v.value_reference: list(v.indices) for v in variables.of_kind("input")}
    if with_states:
        columns.update({v.value_reference: [layout.n_external + i for i in v.indices]
                        for v in variables.of_kind("state")})
    out: dict[int, list[int]] = {}
    for v in variables.variables:
        if v.kind not in ("output", "derivative"):
            continue
        pattern = js if v.kind == "output" else jd
        deps = []
        if pattern is not None:
            for vr, cols in columns.items():
                if any(pattern.has_nz(row, col) for row in v.indices for col in cols):
                    deps.append(vr)
        out[v.value_reference] = sorted(deps)
    return out
