"""A whole run as one compiled function: the scheduler traced with CasADi symbols.

When every block of a diagram is symbolic, nothing in the scheduler's timing
depends on values: the sample instants are integer ticks, and the integration
intervals end at ticks and at delay breakpoints (piece ends plus delays). So the
scheduler can be run once with CasADi symbols instead of numbers -- the same
code (:class:`~blockrc.simulation.simulator.Simulator`), with the state, held
outputs, parameters and inputs as MX symbols -- and what it computes becomes one
function

    run(xc0, xd0, held0, p, ext) -> (states at every recorded point,
                                     signals at every recorded point,
                                     final xc, xd, held)

with the events (fused event functions), the integration (classical Runge-Kutta
steps that land on every recorded Chebyshev-Lobatto node, at most ``step_s``
long) and the delay history (Chebyshev fits, linear maps) inside. With
``jit=True`` the function is generated as C and compiled once (cached by hash,
:mod:`~blockrc.simulation.codegen`); then a run makes one call and no Python runs
between its start and its end. Runs of many contexts are one call of the mapped
function (:func:`~blockrc.simulation.batch.simulate_batch`).

Select it with ``SimulationOptions(method="rk4", step_s=...)``. The step is
fixed: accuracy is set by ``step_s`` (the RK4 error scales as ``step_s**4``), not
by ``rtol``/``atol``.
"""

from __future__ import annotations

import bisect
import math
from typing import Any, Optional

import casadi as ca
import numpy as np

from ..errors import SimulationError
from ..framework.diagram import Diagram
from .codegen import compile_functions, compile_library
from .engines import CompiledEngine
from .history import fit_matrix
from .options import SimulationOptions
from .simulator import NumericBackend, Simulator, _cached


#: Flags for the run's glue code (long, straight-line; optimising it costs minutes of gcc).
GLUE_CFLAGS = ("-O0", "-fPIC", "-shared")


class _Recorder:
    """Collects the traced intervals (times numeric, values symbolic)."""

    def __init__(self) -> None:
        self.pieces: list[tuple[np.ndarray, Any, Any]] = []
        self.events: list[float] = []

    def append(self, times: np.ndarray, xs: Any, sig: Any) -> None:
        self.pieces.append((times, xs, sig))

    def drop_last(self) -> None:
        times, xs, sig = self.pieces[-1]
        if len(times) == 1:
            self.pieces.pop()
        else:
            self.pieces[-1] = (times[:-1], xs[:, :-1], sig[:, :-1])


class _Tracer:
    """The scheduler run on CasADi MX symbols (values in columns).

    A :class:`~blockrc.simulation.simulator.Simulator` whose backend is
    :class:`_TracingBackend`: the same event and interval logic, with the state,
    held outputs, parameters and inputs as symbols.
    """

    def __init__(self, diagram: Diagram, options: SimulationOptions, externals: Optional[dict[Any, ca.Function]] = None) -> None:
        self.sim = sim = Simulator(diagram, None, options.with_(jit=False), backend=lambda s: _TracingBackend(s, self))
        self.externals = externals or {}  # compiled versions of the inner functions, by key
        self.made: dict[Any, ca.Function] = {}  # the inner functions this trace called
        self.layout = lay = sim.layout
        self.options = sim.options
        self.engine = sim.engine
        self.flat = sim.flat
        self.sym_xc = ca.MX.sym("xc0", lay.nx)
        self.sym_xd = ca.MX.sym("xd0", lay.n_xd)
        self.sym_held = ca.MX.sym("held0", lay.n_held)
        self.sym_p = ca.MX.sym("p", lay.n_params)
        self.sym_ext = ca.MX.sym("ext", lay.n_external)
        self.rec = _Recorder()
        sim.result.events = self.rec.events  # the scheduler appends event times here
        self._step = self._rk4_step()

    def _inner(self, key: Any, make: Any) -> ca.Function:
        """An inner function of the run (compiled when given in ``externals``)."""
        if key not in self.made:
            self.made[key] = make()
        return self.externals.get(key, self.made[key])

    def trace(self, start: float, stop: float) -> None:
        sim = self.sim
        sim.initial_context.time = start
        sim.initialize()
        st = sim.state
        st.xc, st.xd, st.held = self.sym_xc, self.sym_xd, self.sym_held
        st.p, st.ext = self.sym_p, self.sym_ext
        while (span := sim.next_interval(stop)) is not None:
            sim.backend.interval(*span)

    # ------------------------------------------------------------ integration
    def _rk4_step(self) -> ca.Function:
        fused = self.engine.fused  # type: ignore[union-attr]
        x, t, h = ca.SX.sym("x", self.layout.nx), ca.SX.sym("t"), ca.SX.sym("h")
        xd, held, hist, p, ext = fused.xd, fused.held, fused.hist, fused.p, fused.ext
        par = ca.vertcat(xd, held, hist, p, ext)

        def f(tt: Any, xx: Any) -> Any:
            return fused.ode_fn(tt, xx, xd, held, hist, p, ext)

        k1 = f(t, x)
        k2 = f(t + h / 2, x + h / 2 * k1)
        k3 = f(t + h / 2, x + h / 2 * k2)
        k4 = f(t + h, x + h * k3)
        return ca.Function("blockrc_rk4_step", [x, t, h, par], [x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)])

    def _integrate(self, times: np.ndarray, par: Any, xc: Any) -> Any:
        """States at ``times`` (columns), by RK4 steps of at most ``step_s`` between nodes."""
        if self.layout.nx == 0:
            return ca.MX(0, len(times))
        step_s = float(self.options.step_s)  # type: ignore[arg-type]
        starts, sizes, ends = [], [], []
        for a, b in zip(times[:-1], times[1:]):
            n = max(1, math.ceil((b - a) / step_s - 1e-9))
            h = (b - a) / n
            starts += [a + k * h for k in range(n)]
            sizes += [h] * n
            ends.append(len(starts) - 1)
        count = len(starts)
        steps = self._inner(("rk4", count), lambda: self._step.mapaccum(f"blockrc_rk4_{count}", count))
        states = steps(xc, ca.DM(np.array(starts)[None, :]), ca.DM(np.array(sizes)[None, :]), par)
        return ca.horzcat(xc, *[states[:, k] for k in ends])


class _TracingBackend(NumericBackend):
    """The scheduler's evaluation on symbols: inner functions called on MX values."""

    records_zero_length_runs = False

    def __init__(self, sim: Simulator, tracer: _Tracer) -> None:
        super().__init__(sim)
        self.tracer = tracer

    def history_vector(self, ta: float, tb: float) -> Any:
        parts = []
        for slot, track in zip(self.sim.layout.delays, self.sim.state.tracks):
            a, b, coefs = track.piece_at(0.5 * (ta + tb) - slot.spec.delay_s)
            parts += [ca.MX(a), ca.MX(b), ca.vec(ca.MX(coefs) if isinstance(coefs, np.ndarray) else coefs)]
        return ca.vertcat(*parts) if parts else ca.MX(0, 1)

    def sample_hit(self, t: float, hitting: frozenset[int], hist: Any) -> Any:
        st = self.sim.state
        engine = self.sim.engine
        assert isinstance(engine, CompiledEngine)
        fn = self.tracer._inner(("event", hitting), lambda: engine.event_function(hitting))
        sig, st.xd, st.held = fn(t, st.xc, st.xd, st.held, hist, st.p, st.ext)
        return sig

    def record_final(self, t: float, signals: Any) -> None:
        self.tracer.rec.append(np.array([t]), self.sim.state.xc, signals)
        self.sim.state.final_point = True

    def interval(self, ta: float, tb: float) -> None:
        sim, tracer = self.sim, self.tracer
        lay, st = sim.layout, sim.state
        hist = self.history_vector(ta, tb)
        engine = sim.engine
        assert isinstance(engine, CompiledEngine)
        times = ta + (tb - ta) * engine.nodes
        times[-1] = tb
        par = ca.vertcat(st.xd, st.held, hist, st.p, st.ext)
        xs = tracer._integrate(times, par, st.xc)
        signals = tracer._inner(("signals",), lambda: engine.signals_map)
        sig = signals(ca.DM(times[None, :]), xs, st.xd, st.held, hist, st.p, st.ext)
        if st.final_point:
            tracer.rec.drop_last()
            st.final_point = False
        tracer.rec.append(times, xs, sig)
        st.xc = xs[:, -1]
        st.t = tb
        st.events_done = False
        fit_k = ca.DM(fit_matrix(len(times)))
        for slot, track in zip(lay.delays, st.tracks):
            sid = sim.flat.leaves[slot.leaf].input_signals[slot.spec.port_index]
            rows = lay.signal[sid]
            track.add(ta, tb, ca.mtimes(fit_k, sig[rows.start : rows.stop, :].T))
            bisect.insort(st.breaks, tb + slot.spec.delay_s)
            track.forget_before(tb - 2 * slot.spec.delay_s)


class UnrolledRun:
    """One diagram's run from ``start`` to ``stop`` as a (compiled) CasADi function.

    Attributes
    ----------
    function : casadi.Function
        ``run(xc0, xd0, held0, p, ext) -> (xs, signals, xc, xd, held)``, values in
        columns (one column per recorded point).
    times : ndarray
        The recorded instants.
    events : list of float
        The sample instants processed.
    """

    def __init__(self, diagram: Diagram, start: float, stop: float, options: SimulationOptions) -> None:
        tracer = self._trace(diagram, start, stop, options, None)
        stem = "blockrc_run_" + "".join(c if c.isalnum() else "_" for c in diagram.name)[:40]
        inner_library = None
        if options.jit:  # the hot inner functions at -O2, traced again as externals
            made = list(tracer.made.items())
            inner_library = compile_library([fn for _, fn in made], f"{stem}_inner")
            externals = {key: ca.external(fn.name(), str(inner_library)) for key, fn in made}
            tracer = self._trace(diagram, start, stop, options, externals)
        pieces = tracer.rec.pieces
        self.times = np.concatenate([p[0] for p in pieces]) if pieces else np.zeros(0)
        #: Recorded points per interval (the result keeps one Chebyshev piece per interval)
        self.piece_sizes = [len(p[0]) for p in pieces]
        self.events = list(tracer.rec.events)
        xs = ca.horzcat(*[p[1] for p in pieces]) if pieces else ca.MX(tracer.layout.nx, 0)
        sig = ca.horzcat(*[p[2] for p in pieces]) if pieces else ca.MX(tracer.layout.n_signals, 0)
        end = tracer.sim.state
        fn = ca.Function(
            "blockrc_run",
            [tracer.sym_xc, tracer.sym_xd, tracer.sym_held, tracer.sym_p, tracer.sym_ext],
            [xs, sig, end.xc, end.xd, end.held],
            ["xc0", "xd0", "held0", "p", "ext"], ["xs", "signals", "xc", "xd", "held"],
        )
        if inner_library is not None:  # the glue: straight-line calls and copies, -O0 compiles fast
            (fn,) = compile_functions([fn], stem, flags=GLUE_CFLAGS, link=[inner_library])
        self.function = fn
        self._maps: dict[int, ca.Function] = {}

    @staticmethod
    def _trace(
        diagram: Diagram, start: float, stop: float, options: SimulationOptions, externals: Optional[dict[Any, ca.Function]]
    ) -> "_Tracer":
        tracer = _Tracer(diagram, options, externals)
        tracer.trace(start, stop)
        return tracer

    def mapped(self, n: int) -> ca.Function:
        """The run function mapped over ``n`` runs (values stacked as columns)."""
        if n not in self._maps:
            self._maps[n] = self.function.map(n)
        return self._maps[n]


def unrolled_run(sim: Simulator, stop: float) -> UnrolledRun:
    """The (cached) unrolled run of ``sim``'s diagram over ``[sim.time, stop]``."""
    o = sim.options
    start = sim.time
    key = ("unrolled", start, float(stop), o.nodes, o.step_s, o.max_interval_s, o.jit)
    return _cached(sim.diagram, key, lambda: UnrolledRun(sim.diagram, start, float(stop), o))


def raise_if_not_unrollable(sim: Simulator) -> None:
    """Raise unless the run can be traced: every block symbolic, no state or time events."""
    if sim.has_events:
        names = [leaf.path for leaf in sim.flat.leaves if leaf.block.witnesses or leaf.block.time_events]
        raise SimulationError(
            "method='rk4' compiles the whole run ahead of time and cannot place events whose instants depend on values",
            found=f"blocks with witnesses or time events: {names[:5]}",
            hint="use method='bdf' (CVODES, compiled) or the interpreted path",
        )
    bad = [leaf.path for leaf in sim.flat.leaves if not leaf.block.symbolic]
    if bad:
        raise SimulationError(
            "method='rk4' compiles the whole run and needs every block to be symbolic",
            found=f"non-symbolic blocks: {bad[:5]}", hint="use method='bdf' (CVODES) or the interpreted path",
        )
