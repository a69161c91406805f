"""A whole run as one compiled function, planned by the scheduler and cached on disk.

When every block of a diagram is symbolic, nothing in the scheduler's timing
depends on values: the sample instants are integer ticks, and the integration
intervals end at ticks and at delay breakpoints (piece ends plus delays). So the
scheduler (:class:`~blockrc.simulation.simulator.Simulator`) runs once with the
values left out and writes down the run's plan -- every event, interval and
read of the delay history (:mod:`~blockrc.simulation.run_plan`). From the plan
:mod:`~blockrc.simulation.run_builder` builds one function

    run(xc0, xd0, p, ext) -> (states at every recorded point,
                                     recorded signals at every recorded point,
                                     final xc, xd, held)

with the events (fused event functions), the integration (classical Runge-Kutta
steps that land on every recorded Chebyshev-Lobatto node, at most ``step_s``
long) and the delay history (Chebyshev fits) inside; alike intervals share one
function, iterated with ``mapaccum``. With ``jit=True`` the function is
generated as C and compiled; then a run makes one call and no Python runs
between its start and its end. Runs of many contexts are one call of the mapped
function (:func:`~blockrc.simulation.batch.simulate_batch`).

Compile once, everywhere: the function is stored in the cache folder under the
hash of what it is built from (:mod:`~blockrc.simulation.run_cache`), so any
later process or Dask worker with the same diagram loads it without tracing
and without calling the C compiler.

Select it with ``SimulationOptions(whole_run=True, step_s=...)`` (RK4). The step is
fixed: accuracy is set by ``step_s`` (the RK4 error scales as ``step_s**4``), not
by ``rtol``/``atol``. ``record=`` names the signals to compute (default: all).
"""

from __future__ import annotations

import bisect
from typing import Any, Optional

import casadi as ca
import numpy as np

from ..errors import NonFiniteValueError, SimulationError
from ..framework.diagram import Diagram
from . import cache, run_cache
from .codegen import compile_source, generate_source, machine_tag, optimising_flags
from .history import unit_nodes
from .options import SimulationOptions
from .recording import recorded_signals
from .result import SimulationResult
from .run_builder import RunBuilder
from .run_plan import PieceRef, Read, RunPlan, Unit
from .simulator import NumericBackend, Simulator, _cached



class _Tracer:
    """The scheduler run once without values: it writes down the run's plan.

    A :class:`~blockrc.simulation.simulator.Simulator` whose backend
    (:class:`_PlanningBackend`) records every event, interval and history read
    instead of computing values; the same event and interval logic as a numeric run.
    """

    def __init__(self, diagram: Diagram, options: SimulationOptions) -> None:
        self.plan = RunPlan(0.0, 0.0)
        self.sim = Simulator(diagram, None, options.with_(jit=False), backend=lambda sim: _PlanningBackend(sim, self))
        self.layout, self.flat, self.engine = self.sim.layout, self.sim.flat, self.sim.engine
        self._unit: Optional[Unit] = None
        self._pieces: list[int] = []

    @property
    def context(self) -> Any:
        return self.sim.initial_context

    def trace(self, stop: float) -> None:
        sim = self.sim
        sim.initialize()
        st = sim.state
        plan = self.plan
        plan.start, plan.stop = float(st.t), float(stop)
        for s, track in enumerate(st.tracks):  # number the initial history's pieces
            plan.initial_pieces.append([coefs for _, _, coefs in track.pieces])
            plan.initial_bounds.append([(a, b) for a, b, _ in track.pieces])
            track.replace_pieces([(a, b, PieceRef(s, i)) for i, (a, b, _) in enumerate(track.pieces)])
            self._pieces.append(len(track.pieces))
        while (span := sim.next_interval(stop)) is not None:
            sim.backend.interval(*span)
        plan.events = list(sim.result.events)  # the instants the scheduler processed

    def open_unit(self, t: float) -> Unit:
        if self._unit is None:
            self._unit = Unit(float(t), tuple(self._pieces))
            self.plan.units.append(self._unit)
        return self._unit


class _PlanningBackend(NumericBackend):
    """Evaluation for a planning trace: events and intervals are written into units."""

    records_zero_length_runs = False

    def __init__(self, sim: Simulator, tracer: _Tracer) -> None:
        super().__init__(sim)
        self.tracer = tracer

    def start(self) -> None:
        pass  # the built function computes the outputs before the first hit itself

    def history_vector(self, ta: float, tb: float) -> Any:
        reads = []
        for slot, track in zip(self.sim.layout.delays, self.sim.state.tracks):
            a, b, ref = track.piece_at(0.5 * (ta + tb) - slot.spec.delay_s)
            reads.append(Read(ref.slot, ref.index, float(a), float(b)))
        return tuple(reads)

    def sample_hit(self, t: float, hitting: frozenset[int], hist: Any) -> Any:
        unit = self.tracer.open_unit(t)
        unit.hitting, unit.event_reads = frozenset(hitting), tuple(hist)
        return unit  # the values are computed by the built function

    def record_final(self, t: float, signals: Any) -> None:
        self.tracer.open_unit(t).final = True
        self.tracer._unit = None
        self.sim.state.final_point = True

    def interval(self, ta: float, tb: float) -> None:
        tracer, st = self.tracer, self.sim.state
        unit = tracer.open_unit(ta)
        unit.end, unit.interval_reads = float(tb), self.history_vector(ta, tb)
        for s, (slot, track) in enumerate(zip(self.sim.layout.delays, st.tracks)):
            track.add(ta, tb, PieceRef(s, tracer._pieces[s]))
            tracer._pieces[s] += 1
            bisect.insort(st.breaks, tb + slot.spec.delay_s)
            track.forget_before(tb - 2 * slot.spec.delay_s)
        st.t = tb
        st.final_point = False
        st.events_done = False
        tracer._unit = None


class UnrolledRun:
    """One diagram's run from ``start`` to ``stop`` as a (compiled) CasADi function.

    Loaded from the cache folder when a run of the same content was made before
    (by any process); otherwise built from the plan (counted as a ``trace`` by
    :func:`~blockrc.simulation.cache.counters`), compiled when ``options.jit``
    (a ``compile``) and stored.

    Attributes
    ----------
    function : casadi.Function
        ``run(xc0, xd0, p, ext) -> (xs, signals, xc, xd, held)``, values in
        columns (one column per recorded point); ``signals`` holds the recorded
        rows only (:attr:`record_rows`).
    times : ndarray
        The recorded instants.
    piece_sizes : list of int
        Recorded points per interval (the result keeps one Chebyshev piece per interval).
    events : list of float
        The sample instants processed.
    key : str
        The content hash the function is stored under.
    """

    def __init__(self, diagram: Diagram, start: float, stop: float, options: SimulationOptions) -> None:
        tracer = _Tracer(diagram, options)
        tracer.context.time = start
        tracer.trace(stop)
        layout = self._layout = tracer.layout
        self.record = recorded_signals(tracer.flat, options.record)
        ids = range(len(tracer.flat.signals)) if self.record is None else self.record
        self.record_rows = [r for sid in ids for r in range(layout.signal[sid].start, layout.signal[sid].stop)]
        fused = tracer.engine.fused  # type: ignore[union-attr]
        self._flags = optimising_flags() if options.jit else ()
        shape = {"nodes": options.nodes, "step_s": options.step_s, "max_interval_s": options.max_interval_s,
                 "jit": bool(options.jit), "cflags": list(self._flags),
                 "machine": machine_tag() if "-march=native" in self._flags else None}
        self.key = run_cache.run_key(fused, layout, tracer.plan, shape, self.record)
        jit = bool(options.jit)
        loaded = _LOADED.pop(self.key, None) or run_cache.load(self.key, jit)
        if loaded is None:
            with cache.lock(f"run_{self.key}"):  # another process may be making it: wait, then load it
                loaded = run_cache.load(self.key, jit) or self._make(tracer, fused, options)
        _LOADED[self.key] = loaded
        while len(_LOADED) > MAX_LOADED:
            _LOADED.pop(next(iter(_LOADED)))
        self.function = loaded.function
        self.times = loaded.times
        self.piece_sizes = list(loaded.piece_sizes)
        self.events = list(loaded.events)
        self._maps: dict[int, Any] = {}

    def _make(self, tracer: _Tracer, fused: Any, options: SimulationOptions) -> run_cache.RunArtefacts:
        plan = tracer.plan
        cache.count("trace")
        fn = RunBuilder(fused, tracer.layout, plan, float(options.step_s), self.record).build()  # type: ignore[arg-type]
        nodes = unit_nodes(tracer.layout.nodes)
        times_per_unit = [u.times(nodes) for u in plan.units]
        times = np.concatenate(times_per_unit) if times_per_unit else np.zeros(0)
        sizes = [len(t) for t in times_per_unit]
        library = None
        if options.jit:
            name = run_cache.library_name(self.key)
            library = compile_source(generate_source([fn], name[:-3]), name, self._flags)
            fn = ca.external(run_cache.FUNCTION_NAME, str(library))
        run_cache.save(self.key, fn, times, sizes, plan.events, library)
        return run_cache.RunArtefacts(fn, times, tuple(sizes), tuple(plan.events))

    def arguments(self, context: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The run function's inputs ``(xc0, xd0, p, ext)`` from a context of the diagram."""
        lay = self._layout
        xc = np.concatenate([np.asarray(x, float).reshape(-1) for x in context._xc]) if lay.nx else np.zeros(0)
        xd = np.concatenate([np.asarray(x, float).reshape(-1) for x in context._xd]) if lay.n_xd else np.zeros(0)
        p = np.concatenate([lay.pack_params(i, params) for i, params in enumerate(context._params)]) \
            if lay.n_params else np.zeros(0)
        ext = np.zeros(lay.n_external)
        for name, sl in lay.external.items():
            ext[sl] = context.fixed_input(name)
        return xc, xd, p, ext

    def mapped(self, n: int) -> Any:
        """The run function mapped over ``n`` runs (values stacked as columns)."""
        if n not in self._maps:
            self._maps[n] = self.function.map(n)
        return self._maps[n]

    def evaluate(self, *inputs: np.ndarray) -> list[np.ndarray]:
        """Call the run function (``mapped(n)`` when the inputs have ``n`` columns); dense numpy outputs.

        Goes through CasADi's function buffer: the compiled code reads the
        inputs and writes the outputs in place, without converting matrices.
        """
        n = inputs[0].shape[1] if inputs[0].ndim == 2 else 1
        fn = self.function if n == 1 and inputs[0].ndim == 1 else self.mapped(n)
        return call_in_place(fn, inputs)

    def fill(self, result: SimulationResult, xs: np.ndarray, sig: np.ndarray) -> None:
        """Append one run's outputs to ``result``, one piece per interval.

        Raises :class:`~blockrc.errors.NonFiniteValueError` at the first recorded
        point where a state or recorded signal is NaN or infinite.
        """
        finite = np.all(np.isfinite(sig), axis=0) & np.all(np.isfinite(xs), axis=0)
        if not np.all(finite):
            bad = np.flatnonzero(~finite)
            raise NonFiniteValueError(
                "a signal became NaN or infinite", time=f"first at t = {self.times[bad[0]]!r} s",
                hint="simulate with method='bdf' to name the block",
            )
        if self.record is not None:
            result.compact(self.record)  # the result holds the recorded columns only
        signals, states = sig.T, xs.T
        start = 0
        for size in self.piece_sizes:
            result.append(self.times[start : start + size], states[start : start + size], signals[start : start + size])
            start += size
        result.events = list(self.events)


def call_in_place(fn: Any, inputs: Any) -> list[np.ndarray]:
    """Evaluate the CasADi function ``fn`` on numpy ``inputs`` into new dense numpy outputs (column-major)."""
    buffer, run = fn.buffer()
    keep = []
    for i, value in enumerate(inputs):
        flat = np.ascontiguousarray(np.asarray(value, dtype=float).reshape(-1, order="F"))
        if flat.size != fn.nnz_in(i):
            raise SimulationError("a whole-run input has the wrong size", parameter=fn.name_in(i),
                                  expected=fn.nnz_in(i), found=flat.size)
        keep.append(flat)
        buffer.set_arg(i, flat.data)
    outputs = []
    for i in range(fn.n_out()):
        flat = np.empty(fn.nnz_out(i))
        buffer.set_res(i, flat.data)
        outputs.append(flat.reshape(fn.size_out(i), order="F"))
    run()
    if buffer.ret():
        raise SimulationError("the compiled run failed", found=f"return code {buffer.ret()}")
    return outputs


#: Runs loaded in this process, by key (diagrams of equal content share them), oldest first.
_LOADED: dict[str, run_cache.RunArtefacts] = {}
#: Runs kept loaded at most.
MAX_LOADED = 64


def unrolled_run(sim: Simulator, stop: float) -> UnrolledRun:
    """The (cached) unrolled run of ``sim``'s diagram over ``[sim.time, stop]``."""
    o = sim.options
    start = sim.time
    key = ("unrolled", start, float(stop), o.nodes, o.step_s, o.max_interval_s, o.jit, o.record)
    return _cached(sim.diagram, key, lambda: UnrolledRun(sim.diagram, start, float(stop), o))


def raise_if_not_unrollable(sim: Simulator) -> None:
    """Raise unless the run can be traced: every block symbolic, no state or time events."""
    if sim.has_events:
        names = [leaf.path for leaf in sim.flat.leaves if leaf.block.witnesses or leaf.block.time_events]
        raise SimulationError(
            "the whole run (whole_run=True) is compiled ahead of time and cannot place events whose instants depend on values",
            found=f"blocks with witnesses or time events: {names[:5]}",
            hint="use method='bdf' (CVODES, compiled) or the interpreted path",
        )
    # the continuous part sees the discrete state of non-periodic blocks (modes set by events): none here
    moded = [leaf.path for leaf in sim.flat.leaves if not leaf.is_periodic and leaf.block.initial_discrete_state.size]
    if moded:
        raise SimulationError(
            "the whole run (whole_run=True) is compiled and cannot carry the discrete state of continuous blocks",
            found=f"continuous blocks with discrete state: {moded[:5]}", hint="use method='bdf' (CVODES, compiled)",
        )
    bad = [leaf.path for leaf in sim.flat.leaves if not leaf.block.symbolic]
    if bad:
        raise SimulationError(
            "the whole run (whole_run=True) is compiled and needs every block to be symbolic",
            found=f"non-symbolic blocks: {bad[:5]}", hint="use method='bdf' (CVODES) or the interpreted path",
        )


__all__ = ["UnrolledRun", "unrolled_run", "raise_if_not_unrollable", "call_in_place"]
