"""The hybrid scheduler: exact sample instants, located zero crossings, time events.

One run advances instant to instant. At each event instant the scheduler applies,
in this order, the located zero crossings (state events), the blocks' time
events and the sample hits of periodic blocks (exact integer ticks, see
:class:`~blockrc.framework.sample_time.TickClock`), then iterates until no
witness crosses because of the jumps. Between instants an engine (compiled or
interpreted) integrates the continuous part over intervals that also end at the
breakpoints of delayed inputs; the witnesses are checked on every interval and a
crossing cuts it short. The rules are written in ``docs/semantics.md``.

The run's values live in one :class:`~blockrc.simulation.run_state.RunState`
(``sim.state``); ``sim.context`` snapshots it. The public stepping methods
(:meth:`Simulator.initialize`, :meth:`~Simulator.next_interval`,
:meth:`~Simulator.interval_data`, :meth:`~Simulator.integrate`,
:meth:`~Simulator.accept`) are what batch runs and whole-run tracing use.
"""

from __future__ import annotations

import bisect
import math
import numbers
import weakref
from fractions import Fraction
from typing import Any, Callable, Optional, Union

import numpy as np

from ..deprecation import no_other_keywords, renamed_keywords, required_value
from ..errors import (
    SimulationTerminated,
    DiagramError,
    EventError,
    EventIterationError,
    NonFiniteValueError,
    ParameterError,
    SimulationError,
    SolverError,
    ZenoError,
)
from ..framework.context import Context
from ..framework.diagram import Diagram
from ..framework.layout import Layout
from ..framework.sample_time import to_fraction
from .block_functions import all_finite, quiet_numpy
from .engines import CompiledEngine, InterpretedEngine, IntervalData
from .evaluation import FusedSystem, NumericSystem
from .event_record import Event
from .history import evaluate, fit
from .interrupts import InterruptGuard
from .options import FAST_RATE_FRACTION, SimulationOptions
from .piece_rows import PieceRows
from .recording import recorded_signals
from .result import SimulationResult
from .run_state import RunState
from .start_up import INSTANT_TOLERANCE, held_vector, initial_history, max_interval_s
from .zero_crossing import crossed, first_crossing, locate, polynomial_guess, settle_signs

def _cached(diagram: Diagram, key: Any, make: Any) -> Any:
    """Derived, immutable artefacts per diagram (numeric functions, fused graphs), kept with the diagram."""
    return diagram.derived(("simulation", key), make)


def compiled_available(diagram: Diagram) -> bool:
    """Whether every non-periodic leaf is symbolic (so the compiled path applies)."""
    return all(leaf.block.symbolic for leaf in diagram.flat.leaves if not leaf.is_periodic)


def check_time(value: Any, what: str) -> float:
    """``value`` as a finite float [s], or a :class:`ParameterError` naming it."""
    if isinstance(value, bool) or not isinstance(value, (numbers.Real, Fraction)):
        raise ParameterError(f"{what} must be a number of seconds", parameter=what, found=repr(value)[:80])
    try:
        out = float(value)
    except OverflowError:
        out = math.inf
    if not math.isfinite(out):
        raise ParameterError(f"{what} must be finite", parameter=what, expected="a finite time [s]", found=out)
    return out


#: Most integration intervals (or sample hits) one run may take: beyond, the stop time is refused.
MAX_STEPS_PER_RUN = 1e10

#: Right-hand-side evaluations allowed when re-running a failed interval to name the culprit.
DIAGNOSIS_EVALUATIONS = 20_000


class Simulator:
    """Advances one run of a diagram through time.

    Parameters
    ----------
    diagram : Diagram
        The built diagram.
    context : Context, optional
        Initial values; default ``diagram.create_context()``. The simulator works
        on its own copy, so the caller's context is never changed. A context
        taken from ``sim.context`` continues that run exactly where it stood.
    options : SimulationOptions, optional
        Tolerances, path, nodes per interval, event tolerances, ...
    backend : callable, optional
        ``backend(sim)`` -> the object that evaluates events and intervals (default
        :class:`NumericBackend`; whole-run tracing passes a symbolic one).

    Notes
    -----
    A simulator opens the run resources of its blocks (FMU instances, ...) when
    the run starts and closes them when the run fails, is interrupted or when
    :meth:`close` is called; use it as a context manager, or call
    :func:`simulate`, which closes in ``finally``.

    Examples
    --------
    >>> with Simulator(diagram) as sim:            # doctest: +SKIP
    ...     sim.advance_to(1.0); sim.advance_to(2.0)
    ...     y = sim.result["plant.y"]
    ...     snapshot = sim.context                  # continue later from here
    """

    def __init__(
        self, diagram: Diagram, context: Optional[Context] = None, options: Optional[SimulationOptions] = None,
        backend: Optional[Callable[["Simulator"], "NumericBackend"]] = None,
    ) -> None:
        if not isinstance(diagram, Diagram):
            hint = "call build() on the DiagramBuilder first" if type(diagram).__name__ == "DiagramBuilder" else None
            raise DiagramError("simulate needs a built Diagram", expected="Diagram", found=type(diagram).__name__, hint=hint)
        if context is not None and not isinstance(context, Context):
            raise ParameterError("context must be a Context", expected="diagram.create_context()", found=type(context).__name__)
        if context is not None and context.diagram is not diagram:
            raise ParameterError(
                "the context belongs to another diagram", block=diagram.name,
                expected=f"a context of diagram {diagram.name!r}", found=f"a context of diagram {context.diagram.name!r}",
                hint="create it with diagram.create_context()",
            )
        if options is not None and not isinstance(options, SimulationOptions):
            raise ParameterError("options must be SimulationOptions", found=type(options).__name__)
        self.diagram = diagram
        self.options = options = options or SimulationOptions()
        flat = self.flat = diagram.flat
        self.layout = lay = _cached(diagram, ("layout", options.nodes), lambda: Layout(flat, options.nodes))
        self.initial_context = (context or diagram.create_context()).copy()
        self.numeric: NumericSystem = _cached(diagram, ("numeric", options.nodes), lambda: NumericSystem(flat, lay))
        path = options.engine
        if path == "auto":
            path = "compiled" if compiled_available(diagram) else "interpreted"
        if path == "compiled":
            if not compiled_available(diagram):
                bad = [leaf.path for leaf in flat.leaves if not leaf.block.symbolic and not leaf.is_periodic]
                raise SimulationError(
                    "the compiled path needs every continuous block to be symbolic",
                    found=f"non-symbolic: {bad[:5]}",
                    hint="use engine='interpreted' or 'auto'",
                )
            key = ("compiled", options.nodes, options.rtol, options.atol, options.method, options.max_steps, options.jit)
            self.fused: Optional[FusedSystem] = _cached(diagram, ("fused", options.nodes), lambda: FusedSystem(flat, lay))
            fused = self.fused
            self.engine: Union[CompiledEngine, InterpretedEngine] = _cached(
                diagram, key, lambda: CompiledEngine(fused, lay, options)
            )
        else:
            self.fused = None
            self.engine = InterpretedEngine(self.numeric, lay, options)
        # sample hits are fused when every periodic block is symbolic too (else block by block in Python)
        self.fused_hits = self.fused is not None and all(leaf.block.symbolic for leaf in flat.leaves)
        self.has_events = bool(lay.n_witness or lay.n_time_events)
        #: No signal varies between events (known when every non-periodic block is symbolic).
        self.constant_between_events = lay.nx == 0 and compiled_available(diagram) and _cached(
            diagram, ("fused", options.nodes), lambda: FusedSystem(flat, lay)
        ).constant_between_events
        #: Rates whose blocks the continuous part does not read (state derivative and
        #: delayed signals): their hits need not end an integration interval.
        self.unread_rates = self._unread_rates()
        #: Nothing happens between sample hits (no continuous state, no signal that
        #: depends on time, no events or delays): the run goes from hit to hit.
        self.holds_between_hits = bool(
            self.constant_between_events and not self.has_events and not lay.delays and not options.whole_run
        )
        self.result = SimulationResult(flat, lay)
        self.result.engine = self.engine.name
        self.result.recorded = recorded_signals(flat, options.record)
        self._state: Optional[RunState] = None
        #: The longest integration interval [s].
        self._max_interval = max_interval_s(lay, options)
        #: The rates whose hits end integration intervals.
        self._interval_rates = [r for r in range(len(flat.rates)) if r not in self.unread_rates]
        #: The fastest sample period under FAST_RATE_FRACTION of the longest interval
        #: (intervals it bounds are recorded by their ends), or inf.
        fast = FAST_RATE_FRACTION * self._max_interval
        self._fast_period_s = min((float(r.period) for r in flat.rates if float(r.period) < fast), default=math.inf)
        self._closed = False
        self._finalizer: Optional[weakref.finalize] = None
        #: The request of a block that ended the run early, if one did.
        self.terminated: Optional[SimulationTerminated] = None
        self.backend = (backend or NumericBackend)(self)

    # ------------------------------------------------------------ public
    @property
    def state(self) -> RunState:
        """The run's state (started on first access)."""
        if self._state is None:
            self.initialize()
        assert self._state is not None
        return self._state

    @property
    def started(self) -> bool:
        """Whether the run has started (its state exists)."""
        return self._state is not None

    @property
    def time(self) -> float:
        """Current simulation time [s]."""
        return self._state.t if self._state is not None else float(self.initial_context.time)

    @property
    def context(self) -> Context:
        """A snapshot of the run as a :class:`Context`: states, parameters, time and
        the pending schedule (held outputs, delay histories, events). A new
        :class:`Simulator` from it continues this run exactly."""
        if self._state is None:
            return self.initial_context.copy()
        return snapshot_context(self.initial_context, self.layout, self._state)

    def advance_to(self, stop_time_s: Optional[float] = None, **deprecated: Any) -> SimulationResult:
        """Simulate up to ``stop_time_s`` [s], events at ``stop_time_s`` included (``stop_time=``: deprecated)."""
        renamed = renamed_keywords("Simulator.advance_to", deprecated, {"stop_time": "stop_time_s"})
        no_other_keywords("Simulator.advance_to", deprecated)
        stop = check_time(required_value("Simulator.advance_to", "stop_time_s", stop_time_s, renamed), "stop_time_s")
        if stop < self.time:
            raise SimulationError(
                "cannot advance backwards in time", expected=f"stop_time >= {self.time!r} s (the current time)",
                found=f"stop_time = {stop!r} s", hint="start a new Simulator (or simulate from a context) to go back",
            )
        if self._closed:
            raise SimulationError("the run was closed", hint="start a new Simulator")
        self.check_length(stop)
        if self.options.whole_run:
            try:
                with InterruptGuard():
                    return self._advance_unrolled(stop)
            except (SimulationError, KeyboardInterrupt) as exc:
                exc.partial_result = self.result  # type: ignore[union-attr]
                self.close()
                raise
        try:
            with InterruptGuard() as guard, quiet_numpy():
                self.initialize()
                try:
                    while (span := self.next_interval(stop)) is not None:
                        guard.check()
                        if self.holds_between_hits:
                            self.backend.hold(*span, stop, guard)
                        else:
                            self.backend.interval(*span)
                except SimulationTerminated as end:
                    self._terminate(end, stop)
        except (SimulationError, KeyboardInterrupt) as exc:
            exc.partial_result = self.result  # type: ignore[union-attr]
            self.close()
            raise
        except BaseException:
            self.close()
            raise
        return self.result

    def _terminate(self, end: SimulationTerminated, stop: float) -> None:
        """A block asked to end the run (e.g. an FMU's terminateSimulation): stop at its time."""
        st = self.state
        t_end = min(float(end.context.get("time", st.t)), stop)
        if t_end > st.t:  # it asked for an instant inside the coming interval: integrate up to it
            self.backend.interval(st.t, t_end)
        if st.final_point:
            self.result.drop_last()
        self.backend.record_final(st.t, self.backend.signals_now())
        st.events_done = True
        self.terminated = end
        self.close()

    def check_length(self, stop: float) -> None:
        """Refuse a run that would need more than :data:`MAX_STEPS_PER_RUN` intervals or sample hits."""
        step = min([self._max_interval] + [float(r.period) for r in self.flat.rates])
        steps = (stop - self.time) / step
        if steps > MAX_STEPS_PER_RUN:
            raise ParameterError(
                "the run is too long to simulate", parameter="stop_time",
                expected=f"at most {MAX_STEPS_PER_RUN:.0e} intervals of at most {step:g} s",
                found=f"{steps:.3g} intervals to reach {stop!r} s", hint="simulate a shorter time",
            )

    def close(self) -> None:
        """Close the run's resources (each exactly once); the run cannot continue."""
        if self._finalizer is not None:
            self._finalizer()
        self._closed = True

    def __enter__(self) -> "Simulator":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------ stepping API
    def initialize(self) -> None:
        """Start the run: unpack the context, open run resources, set up histories."""
        if self._state is not None:
            return
        ctx, lay, flat = self.initial_context, self.layout, self.flat
        t = float(ctx.time)
        xc = np.concatenate([np.asarray(x, float) for x in ctx._xc]) if ctx._xc else np.zeros(0)
        xd = np.concatenate([np.asarray(x, float).reshape(-1) for x in ctx._xd]) if ctx._xd else np.zeros(0)
        p = np.concatenate([lay.pack_params(i, ctx._params[i]) for i in range(len(flat.leaves))]) if flat.leaves else np.zeros(0)
        ext = np.zeros(lay.n_external)
        for name, sl in lay.external.items():
            ext[sl] = ctx.fixed_input(name)
        saved: Optional[RunState] = ctx.run_state
        if saved is not None:  # continue a snapshot: its schedule, the context's values
            st = saved.copy()
            st.xc, st.xd, st.p, st.ext = xc, xd, p, ext
        else:
            st = self._fresh_state(t, xc, xd, p, ext)
        self._state = st
        self._open_resources(st)
        if saved is None:
            self.backend.start()

    def next_interval(self, stop: float) -> Optional[tuple[float, float]]:
        """Process the events due now; the next interval ``(ta, tb)`` to integrate,
        or None when the run has reached ``stop``."""
        st = self.state
        t = st.t
        after = None
        for _ in range(self.options.max_event_iterations):
            if not st.events_done:
                after = self.backend.instant()
            st.events_done = True
            if not (st.next_times.size and st.next_times.min() <= t):
                break
            st.events_done = False  # a time event became due at this instant
        else:
            raise EventIterationError("time events at one instant did not settle", time=t)
        if t >= stop:
            if after is None and self.result.empty and self.backend.records_zero_length_runs:
                after = self.backend.signals_now()  # a run of zero length still shows its values
            if after is not None:  # record the values just after the final events
                self.backend.record_final(t, after)
            return None
        clock = self.flat.clock
        tb = stop
        if st.next_tick is not None:
            if not self.unread_rates:
                tb = min(tb, clock.to_time(st.next_tick))
            elif self._interval_rates:  # the hits of the unread rates are processed inside the interval
                tb = min(tb, clock.to_time(min(clock.next_hit(r, st.next_tick) for r in self._interval_rates)))
        if st.next_times.size:
            tb = min(tb, float(st.next_times.min()))
        tol = INSTANT_TOLERANCE * max(1.0, abs(t))
        while st.breaks and st.breaks[0] <= t + tol:
            st.breaks.pop(0)
        if st.breaks and st.breaks[0] < tb - tol:
            tb = st.breaks[0]
        if tb - t > self._max_interval * (1 + INSTANT_TOLERANCE):
            tb = t + self._max_interval
        return t, tb

    def history_vector(self, ta: float, tb: float) -> np.ndarray:
        """The delay-history parameters for the interval ``[ta, tb]``."""
        return self.backend.history_vector(ta, tb)

    def interval_data(self, ta: float, tb: float) -> IntervalData:
        """Everything held fixed while the continuous state is integrated on ``[ta, tb]``."""
        st = self.state
        return IntervalData(st.xd, st.held, self.history_vector(ta, tb), st.p, st.ext, st.resources or None)

    def _unread_rates(self) -> frozenset[int]:
        lay, flat = self.layout, self.flat
        if (self.has_events or not lay.nx or self.options.record_nodes == "all" or self.options.whole_run
                or not compiled_available(self.diagram)):
            return frozenset()  # (a whole run is compiled with one interval per hit)
        # decided on the fused graph on either engine, so both record the same points
        fused = self.fused or _cached(self.diagram, ("fused", lay.nodes), lambda: FusedSystem(flat, lay))
        columns = self.engine.delayed_columns
        out = set()
        for r in range(len(flat.rates)):
            leaves = [leaf for leaf in flat.leaves if leaf.is_periodic and leaf.rate == r]
            held = [i for leaf in leaves for sid in leaf.output_signals for i in range(lay.held[sid].start, lay.held[sid].stop)]
            xd = [i for leaf in leaves for i in range(lay.xd[leaf.index].start, lay.xd[leaf.index].stop)]
            if not fused.continuous_part_reads(held, xd, columns):
                out.add(r)
        return frozenset(out)

    def records_ends_only(self, ta: float, tb: float) -> bool:
        """Whether the interval ``[ta, tb]`` is recorded by its two ends only
        (``SimulationOptions.record_nodes``)."""
        choice = self.options.record_nodes
        if choice != "auto":
            return choice == "ends"
        if self.constant_between_events:
            return True
        fast = self._fast_period_s
        return fast < math.inf and tb - ta <= fast * (1 + INSTANT_TOLERANCE)

    def integrate(self, ta: float, tb: float, data: IntervalData) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Integrate from the current state over ``[ta, tb]``: ``(times, xc, signals)``."""
        try:
            return self.engine.integrate(ta, tb, self.state.xc, data, self.records_ends_only(ta, tb))
        except SolverError as exc:
            self._diagnose(ta, tb, data)
            self._keep_reachable(ta, tb, data, exc)
            raise

    def _keep_reachable(self, ta: float, tb: float, data: IntervalData, exc: SolverError) -> None:
        """After a failed interval: record the part the solver can reach (bisection on the end
        time, a few tries) and say in the error where it stopped and what the state was."""
        lo, hi, kept = ta, tb, None
        for _ in range(8):
            mid = lo + 0.5 * (hi - lo)
            try:
                kept = (mid, self.engine.integrate(ta, mid, self.state.xc, data))
                lo = mid
            except SolverError:
                hi = mid
        if kept is None or not kept[0] > ta:
            exc.context["reached"] = f"t = {ta!r} s"
            return
        t_end, (times, xs, sig) = kept
        if all_finite(xs) and all_finite(sig):
            self.accept(ta, t_end, data, times, xs, sig)
        exc.context["reached"] = f"t = {t_end!r} s (fails before {hi!r} s)"
        exc.context["state"] = np.array2string(xs[-1][:6], precision=4)
        growth = np.max(np.abs(xs[-1])) if xs.size else 0.0
        if growth > 100 * max(1.0, float(np.max(np.abs(xs[0]))) if xs.size else 1.0):
            exc.context["hint"] = ("the state grows without bound (a finite escape time?): check the model, or "
                                   "stop the run before it")

    def accept(self, ta: float, tb: float, data: IntervalData, times: np.ndarray, xs: np.ndarray, sig: np.ndarray) -> None:
        """Record an integrated interval and move the run to its end."""
        lay, st = self.layout, self.state
        ends = self.records_ends_only(ta, tb) and len(times) > 2
        kept = (times[[0, -1]], xs[[0, -1]], sig[[0, -1]]) if ends else (times, xs, sig)
        inner = sig[:, self.engine.delayed_columns] if ends else sig
        if not (all_finite(kept[2]) and all_finite(inner) and all_finite(xs)):
            self.refuse_non_finite(ta, tb, data)
        self.append_pieces([kept])
        self.move_to(ta, tb, sig, xs[-1])

    def refuse_non_finite(self, ta: float, tb: float, data: IntervalData) -> None:
        """Raise :class:`NonFiniteValueError` for the interval ``[ta, tb]``, naming the block if it can."""
        self._diagnose(ta, tb, data)
        raise NonFiniteValueError("a signal became NaN or infinite", time=f"in [{ta!r}, {tb!r}] s")

    def record_rows(self, times: np.ndarray, xs: np.ndarray, sig: np.ndarray, sizes: np.ndarray) -> None:
        """Append consecutive pieces (``sizes`` rows each) to the result, refusing NaN or inf."""
        if not len(sizes):
            return
        if not (bool(np.isfinite(sig).all()) and bool(np.isfinite(xs).all())):
            bad = int(np.flatnonzero(~np.isfinite(sig).all(axis=1) | ~np.isfinite(xs).all(axis=1))[0])
            raise NonFiniteValueError("a signal became NaN or infinite", time=f"at {float(times[bad])!r} s")
        self._continue_final_point()
        self.result.append(times, xs, sig, sizes)

    def append_pieces(self, pieces: list[tuple[np.ndarray, np.ndarray, np.ndarray]]) -> None:
        """Append ``(times, xc, signals)`` pieces to the result, replacing a final point they continue."""
        if pieces:
            self._continue_final_point()
        for piece in pieces:
            self.result.append(*piece)

    def _continue_final_point(self) -> None:
        """Drop the recorded final point: the next interval starts with the same values."""
        if self.state.final_point:
            self.result.drop_last()
            self.state.final_point = False

    def move_to(self, ta: float, tb: float, sig: np.ndarray, x_end: np.ndarray) -> None:
        """Move the run to the end ``tb`` of an accepted interval: its state and every delay's
        history (``sig``: the interval's signals at its nodes)."""
        lay, st = self.layout, self.state
        st.xc = x_end.copy()
        st.t = tb
        st.events_done = False
        for slot, track in zip(lay.delays, st.tracks):
            sid = self.flat.leaves[slot.leaf].input_signals[slot.spec.port_index]
            track.add(ta, tb, fit(sig[:, lay.signal[sid]]))
            bisect.insort(st.breaks, tb + slot.spec.delay_s)
            track.forget_before(tb - 2 * slot.spec.delay_s)

    # ------------------------------------------------------------ set-up
    def _fresh_state(self, t: float, xc: np.ndarray, xd: np.ndarray, p: np.ndarray, ext: np.ndarray) -> RunState:
        lay, flat = self.layout, self.flat
        clock = flat.clock
        next_tick: Optional[int] = None
        if flat.rates:  # the first instant at or after the start where some rate hits
            start = clock.ticks_at_or_after(to_fraction(t))
            next_tick = min(clock.next_hit(r, start) for r in range(len(flat.rates)))
        tracks, breaks = initial_history(lay, t, self._max_interval)
        return RunState(
            t=t, next_tick=next_tick, xc=xc, xd=xd, held=np.zeros(lay.n_held), p=p, ext=ext, tracks=tracks,
            breaks=breaks, signs=np.zeros(lay.n_witness), next_times=np.full(lay.n_time_events, np.inf),
        )

    def _open_resources(self, st: RunState) -> None:
        leaves = self.layout.resource_leaves
        if not leaves:
            return
        st.resources = [None] * len(self.flat.leaves)
        opened: list[tuple[Any, Any]] = []
        for li in leaves:
            spec = self.flat.leaves[li].block.run_resource
            assert spec is not None
            params = self.layout.unpack_params(li, st.p[self.layout.params[li]])
            try:
                handle = spec.open(st.t, params)
            except BaseException:
                _close_all(opened)
                raise
            st.resources[li] = handle
            opened.append((spec.close, handle))
        self._finalizer = weakref.finalize(self, _close_all, opened)

    def _diagnose(self, ta: float, tb: float, data: IntervalData) -> None:
        """Re-run the interval block by block to name the block that produced NaN
        (at most :data:`DIAGNOSIS_EVALUATIONS` evaluations: a diagnosis never hangs)."""
        probe = InterpretedEngine(self.numeric, self.layout, self.options.with_(rtol=1e-6, atol=1e-8, method="RK45"))
        probe.max_evaluations = DIAGNOSIS_EVALUATIONS
        try:
            probe.integrate(ta, tb, self.state.xc, data)
        except NonFiniteValueError:
            raise
        except (SimulationError, ValueError, ArithmeticError):
            return

    # ------------------------------------------------------------ whole-run path
    def _advance_unrolled(self, stop: float) -> SimulationResult:
        """whole_run=True: the whole run is one call of a compiled function."""
        from .unrolled import raise_if_not_unrollable, unrolled_run

        if self._state is not None:
            raise SimulationError(
                "a whole run (whole_run=True) is compiled from its start to its stop time: call advance_to once",
                found=f"second advance_to({stop!r}) at t = {self._state.t!r}",
                hint="simulate to the final time in one call, or use method='bdf'",
            )
        raise_if_not_unrollable(self)
        run = unrolled_run(self, stop)
        out = run.evaluate(*run.arguments(self.initial_context))  # the run computes its own start-up
        self.initialize()
        self.fill_unrolled(run, *out)
        return self.result

    def fill_unrolled(self, run: Any, xs: np.ndarray, sig: np.ndarray, xc: np.ndarray, xd: np.ndarray, held: np.ndarray) -> None:
        """Record the outputs of a whole-run function and move the run to its end."""
        run.fill(self.result, xs, sig)  # one piece per interval, as recorded by the scheduler
        st = self.state
        st.xc, st.xd, st.held = np.asarray(xc).reshape(-1), np.asarray(xd).reshape(-1), np.asarray(held).reshape(-1)
        st.t = float(run.times[-1]) if run.times.size else st.t
        st.events_done = True


class NumericBackend:
    """How a :class:`Simulator` evaluates: numbers, with the engine's functions.

    Whole-run tracing (:mod:`blockrc.simulation.unrolled`) replaces it with a
    backend that runs the same scheduler on CasADi symbols.
    """

    #: A run that ends where it starts records its values once.
    records_zero_length_runs = True

    def __init__(self, sim: Simulator) -> None:
        self.sim = sim
        self._plans: dict[frozenset[int], Any] = {}
        #: The only rate's set, when the diagram has one rate (every hit is a hit of it).
        self._one_rate: Optional[frozenset[int]] = frozenset({0}) if len(sim.flat.rates) == 1 else None
        #: The last history vector: (valid from, valid to, the tracks' revisions, vector, tracks).
        self._history: Optional[tuple[float, float, list[int], np.ndarray, Any]] = None

    # ------------------------------------------------------------ start
    def start(self) -> None:
        """Outputs of periodic blocks before their first hit (rule S4)."""
        sim = self.sim
        st = sim.state
        st.held = held_vector(sim.numeric, sim.layout, st.t, st.xd, st.p, st.resources or None)

    def history_vector(self, ta: float, tb: float) -> np.ndarray:
        """The delay-history parameters for the interval ``[ta, tb]`` (the same array
        while no delayed read moves to another piece and no history changes)."""
        sim = self.sim
        tracks = sim.state.tracks
        t_mid = 0.5 * (ta + tb)
        revisions = [track.revision for track in tracks]
        cached = self._history
        if cached is not None and cached[0] < t_mid < cached[1] and cached[2] == revisions and cached[4] is tracks:
            return cached[3]
        hist = np.zeros(sim.layout.n_history)
        lo, hi = -np.inf, np.inf
        for slot, track in zip(sim.layout.delays, tracks):
            delay = slot.spec.delay_s
            hist[slot.history], a, b = track.parameter_vector_span(t_mid - delay)
            lo, hi = max(lo, a + delay), min(hi, b + delay)
        margin = 1e-14 * max(1.0, abs(t_mid))  # near a piece's end the next call looks again (rounding of t - delay)
        lo, hi = lo + margin, hi - margin
        hist.flags.writeable = False  # shared by the calls that get it
        self._history = (lo, hi, revisions, hist, tracks)
        return hist

    # ------------------------------------------------------------ one instant
    def instant(self) -> Optional[np.ndarray]:
        """Apply the events due at the current time (rules E1-E5); the signals just
        after them, or None if nothing happened."""
        sim = self.sim
        st, lay, clock = sim.state, sim.layout, sim.flat.clock
        t = st.t
        sig: Optional[np.ndarray] = None
        acted = False
        first = not st.started
        st.started = True
        if first and lay.n_time_events:
            self._announce(t, np.zeros(lay.n_time_events, dtype=bool))
        if st.pending is not None:  # E1: the located crossing
            fired, st.pending = st.pending, None
            st.signs[fired] = -st.signs[fired]  # they crossed to the other side
            self._act(t, fired, np.zeros(lay.n_time_events, dtype=bool))
            self._zeno(t)
            acted = True
        timed = np.zeros(lay.n_time_events, dtype=bool)
        if lay.n_time_events:
            timed = st.next_times <= t
            if timed.any():  # E2: time events
                self._act(t, np.zeros(lay.n_witness, dtype=bool), timed)
                acted = True
        hit = st.next_tick is not None and clock.to_time(st.next_tick) <= t
        if hit:  # E2: the sample hit (S2)
            sig = self._hit(st.next_tick)  # type: ignore[arg-type]
        if lay.n_witness and (acted or hit or first):
            if self._iterate(t):  # E4: crossings caused by the jumps
                acted = True
        if lay.n_time_events and (acted or hit):
            self._announce(t, timed)
        if acted:
            sig = self.signals_now()
        return sig

    def _data(self) -> IntervalData:
        t = self.sim.state.t
        return self.sim.interval_data(t, t)

    def signals_now(self) -> np.ndarray:
        """Every signal at the current time and state (an interval of zero length)."""
        st = self.sim.state
        return self.sim.engine.integrate(st.t, st.t, st.xc, self._data())[2][-1]

    def _act(self, t: float, fired: np.ndarray, timed: np.ndarray) -> None:
        sim = self.sim
        st, lay = sim.state, sim.layout
        _, xc, xd = sim.engine.apply_actions(t, st.xc, self._data(), fired, timed)
        if not (all_finite(xc) and all_finite(xd)):
            raise NonFiniteValueError("an event reset or update is not finite", time=t)
        st.xc, st.xd = xc, xd
        for slot in lay.witnesses:
            if fired[slot.elements].any():
                sim.result.add_event(Event(t, "state", sim.flat.leaves[slot.leaf].path, slot.spec.name))
        for slot in lay.time_events:
            if timed[slot.index]:
                sim.result.add_event(Event(t, "time", sim.flat.leaves[slot.leaf].path, slot.spec.name))

    def _iterate(self, t: float) -> bool:
        """Fire the witness elements that crossed because of jumps at ``t`` until
        none does (E4); settle the signs (E7). True if any fired."""
        sim = self.sim
        st, lay, opts = sim.state, sim.layout, sim.options
        fired_any = False
        for _ in range(opts.max_event_iterations):
            g, rate = sim.engine.witness(np.array([t]), st.xc[None, :], self._data())
            # an element resting exactly on zero at an event instant does not fire again
            now = crossed(g[0], st.signs, lay.witness_rising, lay.witness_falling) & (g[0] != 0)
            st.signs[now] = -st.signs[now]
            st.signs = settle_signs(st.signs, g[0], rate[0])
            if not now.any():
                return fired_any
            self._act(t, now, np.zeros(lay.n_time_events, dtype=bool))
            fired_any = True
        names = sorted({sim.flat.leaves[s.leaf].path + ":" + s.spec.name for s in lay.witnesses})
        raise EventIterationError(
            "events at one instant did not settle", time=t, expected=f"at most {opts.max_event_iterations} iterations",
            found=f"witnesses still crossing: {names[:6]}", hint="a reset that re-triggers its own witness chatters",
        )

    def _announce(self, t: float, fired: np.ndarray) -> None:
        """Ask every time event for its next instant; ``fired``: the ones that just fired."""
        sim = self.sim
        st, lay = sim.state, sim.layout
        times = np.asarray(sim.engine.next_times(t, st.xc, self._data()), dtype=float).reshape(-1)
        for slot in lay.time_events:
            value = times[slot.index]
            if np.isnan(value) or (fired[slot.index] and value <= t):
                raise EventError(
                    "a time event does not advance", block=sim.flat.leaves[slot.leaf].path, port=slot.spec.name,
                    time=t, expected=f"next_time > {t!r} s after the event", found=float(value),
                    hint="next_time must announce an instant after the one just processed (or inf)",
                )
        st.next_times = times

    def _zeno(self, t: float) -> None:
        sim = self.sim
        st, opts = sim.state, sim.options
        if t - st.last_state_event < opts.zeno_gap_s:
            st.short_gaps += 1
        else:
            st.short_gaps = 0
        st.last_state_event = t
        if st.short_gaps >= opts.zeno_events:
            recent = [e for e in sim.result.recent_events(3 * opts.zeno_events) if e.kind == "state"]
            blocks = sorted({f"{e.block}:{e.name}" for e in recent})
            raise ZenoError(
                "state events accumulate (Zeno behaviour or chattering)", time=t,
                found=f"{opts.zeno_events} consecutive events less than {opts.zeno_gap_s} s apart, from {blocks[:4]}",
                hint="model what happens at the accumulation point (e.g. a ball comes to rest below a speed), "
                "or add hysteresis to the switching block",
            )

    def _interval_with_inner_hits(self, ta: float, tb: float) -> None:
        """Integrate ``[ta, tb]`` once and process the hits inside it (rates the
        continuous part does not read, :attr:`Simulator.unread_rates`): each at the
        state interpolated from the interval's nodes, the run recorded by pieces
        from hit to hit (their ends and the interval's nodes inside them)."""
        sim = self.sim
        st, clock, engine = sim.state, sim.flat.clock, sim.engine
        data = sim.interval_data(ta, tb)
        times, xs, sig = sim.integrate(ta, tb, data)
        if not (all_finite(xs) and all_finite(sig[:, engine.delayed_columns])):
            sim.refuse_non_finite(ta, tb, data)
        coefs = fit(xs)
        rows = PieceRows()
        rows.add(ta, xs[0], sig[0])
        t_prev = ta
        node = 1  # the next of the interval's nodes not yet recorded
        hit_before = False

        def piece_to(t_end: float, x_end: np.ndarray) -> None:
            """The piece from the last hit to ``t_end``: its ends and the interval's nodes inside it.
            Before the first hit the interval's own signals hold; after it, the ones with the new held values."""
            nonlocal node
            now = None  # the discrete state and held outputs since the last hit (a hit may change them in place)
            while node < len(times) - 1 and times[node] < t_end:
                if times[node] > t_prev:
                    if hit_before:
                        now = now or (st.xd.copy(), st.held.copy())
                        rows.add(float(times[node]), xs[node], None, *now)
                    else:
                        rows.add(float(times[node]), xs[node], sig[node])
                node += 1
            if t_end == tb and not hit_before:
                rows.add(t_end, x_end, sig[-1])
            else:
                rows.add(t_end, x_end, None, *(now or (st.xd.copy(), st.held.copy())))
            rows.end_piece()

        hit_times = self._hit_times_before(tb)
        at_hits = evaluate(ta, tb, coefs, hit_times) if len(hit_times) else xs[:0]  # the state at every hit, at once
        k = 0
        try:
            while st.next_tick is not None and (tk := clock.to_time(st.next_tick)) < tb:
                xk = at_hits[k] if k < len(hit_times) and hit_times[k] == tk else evaluate(ta, tb, coefs, tk)
                k += 1
                piece_to(tk, xk)
                st.t, st.xc = tk, xk
                rows.add(tk, xk, self._hit(st.next_tick))  # the next piece starts just after the hit
                t_prev, hit_before = tk, True
        except SimulationTerminated:
            sim.record_rows(*rows.arrays(engine, data))  # the run up to the hit that ended it
            raise
        piece_to(tb, xs[-1])
        sim.record_rows(*rows.arrays(engine, data))
        sim.move_to(ta, tb, sig, xs[-1])

    def _hit_times_before(self, tb: float) -> np.ndarray:
        """The instants of the coming sample hits before ``tb``."""
        clock, tick = self.sim.flat.clock, self.sim.state.next_tick
        times = []
        while tick is not None and (t := clock.to_time(tick)) < tb:
            times.append(t)
            tick = self._tick_after(tick)
        return np.array(times)

    def _tick_after(self, tick: int) -> int:
        """The first sample hit of any rate after ``tick``."""
        clock = self.sim.flat.clock
        if self._one_rate:
            return clock.next_hit(0, tick + 1)
        return min(clock.next_hit(r, tick + 1) for r in range(len(self.sim.flat.rates)))

    def _hit(self, tick: int) -> np.ndarray:
        sim = self.sim
        st, clock = sim.state, sim.flat.clock
        t = clock.to_time(tick)
        hitting = self._one_rate or frozenset(r for r in range(len(sim.flat.rates)) if clock.hits(r, tick))
        hist = sim.history_vector(t, t) if sim.layout.delays else _EMPTY
        sig = self.sample_hit(t, hitting, hist)
        sim.result.add_sample_instant(t)
        st.next_tick = self._tick_after(tick)
        return sig

    def sample_hit(self, t: float, hitting: frozenset[int], hist: np.ndarray) -> np.ndarray:
        """Evaluate and update the blocks of the rates ``hitting`` at ``t``; the signals."""
        sim = self.sim
        st = sim.state
        sig = None
        if sim.fused_hits:
            assert isinstance(sim.engine, CompiledEngine)
            out = sim.engine.event_function(hitting)(t, st.xc, st.xd, st.held, hist, st.p, st.ext)
            sig, xd, held = (np.asarray(v).reshape(-1) for v in out)
            if all_finite(sig) and all_finite(xd):
                st.xd, st.held = xd, held
            else:
                sig = None  # evaluate block by block: names the block that produced NaN
        elif sim.fused is not None and hitting <= st.hit_rates:  # (a first hit meets its run resources block by block)
            sig = self._hit_partly_fused(t, hitting, hist)
        if sig is None:
            sig = self._hit_numeric(t, hitting, hist)
        if not hitting <= st.hit_rates:
            st.hit_rates = st.hit_rates | hitting
        return sig

    def _hit_partly_fused(self, t: float, hitting: frozenset[int], hist: np.ndarray) -> Optional[np.ndarray]:
        """A hit with non-symbolic periodic blocks in one fused call: their outputs
        before it (those with feedthrough from the inputs a first call gives), their
        updates after it. None where that does not apply (see
        :meth:`FusedSystem.opaque_hit_fn`; a value is not finite: block by block names it)."""
        sim = self.sim
        st = sim.state
        plan = self._plans.get(hitting)
        if plan is None:
            plan = self._plans[hitting] = self._plan_partly_fused(hitting)
        if not plan:
            return None
        fn, outputs, updates, feeding = plan
        res = st.resources or None
        xd, p = st.xd, st.p
        given = [  # no feedthrough: the inputs are not known yet (NaN, as block by block)
            num.output(port, t, _EMPTY, xd[xs], unknown, p[ps], res[li] if res else None)
            for num, port, li, xs, ps, unknown in outputs
        ]
        if feeding is not None:
            inputs_fn, fed, padding = feeding  # (the outputs with feedthrough are not read by the first call)
            known = np.concatenate(given + [padding]) if given else padding
            (values,) = inputs_fn(t, st.xc, xd, st.held, hist, p, st.ext, known)
            if not all_finite(values):
                return None
            for num, port, li, xs, ps, unknown, places, _ in fed:
                u = list(unknown)
                for k, a, b in places:
                    u[k] = values[a:b]
                given.append(num.output(port, t, _EMPTY, xd[xs], u, p[ps], res[li] if res else None))
        given_values = given[0] if len(given) == 1 else np.concatenate(given) if given else _EMPTY
        sig, xd_next, held = fn(t, st.xc, xd, st.held, hist, p, st.ext, given_values)
        if not (all_finite(sig) and all_finite(xd_next)):
            return None
        st.held = held  # the outputs of this hit stand even if an update ends the run
        for num, li, xs, ps, columns in updates:
            u = [sig[c] for c in columns] if columns is not None else sim.numeric.leaf_inputs(li, t, sig, hist)
            xd_next[xs] = num.update(t, _EMPTY, xd[xs], u, p[ps], res[li] if res else None)
        st.xd = xd_next
        return sig

    def _plan_partly_fused(self, hitting: frozenset[int]) -> Any:
        """What :meth:`_hit_partly_fused` calls for the rates ``hitting`` (None: it does not apply)."""
        sim = self.sim
        lay = sim.layout
        assert isinstance(sim.engine, CompiledEngine)
        found = sim.engine.opaque_hit_function(hitting)
        if found is None:
            return None
        made, leaves = found
        outputs = []
        for sid in made.outside:
            s = sim.flat.signals[sid]
            leaf = sim.flat.leaves[s.leaf]
            widths = list(leaf.input_widths) + [leaf.input_widths[d.port_index] for d in leaf.block.delayed_inputs]
            unknown = tuple(np.full(w, np.nan) for w in widths)
            outputs.append((sim.numeric.leaves[s.leaf], s.port, s.leaf, lay.xd[s.leaf], lay.params[s.leaf], unknown))
        known, fed = outputs[:made.known], outputs[made.known:]
        feeding = None
        if made.inputs is not None:  # where each known input port is in the first call's result
            offset = 0
            entries: list[tuple[Any, ...]] = []
            for (num, port, li, xs, ps, unknown), ports, sid in zip(fed, made.ports, made.outside[made.known:]):
                places = []
                for k in ports:
                    places.append((k, offset, offset + len(unknown[k])))
                    offset += len(unknown[k])
                entries.append((num, port, li, xs, ps, unknown, places, sim.flat.signals[sid].width))
            feeding = (made.inputs, entries, np.zeros(sum(entry[-1] for entry in entries)))
        updates = []
        for li in leaves:
            leaf = sim.flat.leaves[li]
            # the inputs' columns of the signals (None: it reads delayed inputs too, from the history)
            columns = None if leaf.block.delayed_inputs else [lay.signal[sid] for sid in leaf.input_signals]
            updates.append((sim.numeric.leaves[li], li, lay.xd[li], lay.params[li], columns))
        return made.hit, known, updates, feeding

    def _hit_numeric(self, t: float, hitting: frozenset[int], hist: np.ndarray) -> np.ndarray:
        sim = self.sim
        flat, lay, st = sim.flat, sim.layout, sim.state
        xd = [st.xd[sl] for sl in lay.xd]
        res = st.resources or None
        sig = sim.numeric.signals(t, st.xc, xd, st.held, hist, st.p, st.ext, set(hitting), res)
        new_xd = {}
        for leaf in flat.leaves:
            if leaf.rate in hitting and leaf.block.update_callback is not None:
                u = sim.numeric.leaf_inputs(leaf.index, t, sig, hist)
                new_xd[leaf.index] = sim.numeric.leaves[leaf.index].update(
                    t, np.zeros(0), xd[leaf.index], u, st.p[lay.params[leaf.index]], res[leaf.index] if res else None
                )
        xdv = st.xd.copy()
        for i, x in new_xd.items():
            xdv[lay.xd[i]] = x
        st.xd = xdv
        return sig

    def hold(self, ta: float, tb: float, stop: float, guard: Any = None) -> None:
        """Go from hit to hit while nothing happens between them (the simulator's
        ``holds_between_hits``): record each interval ``[t_k, t_k+1]`` with the
        signals just after the hit at ``t_k``, from ``ta`` until ``stop`` or an
        instant that is not a sample hit."""
        sim = self.sim
        st, to_time = sim.state, sim.flat.clock.to_time
        sig = self.signals_now()
        sim.append_pieces([(np.array([ta, tb]), np.zeros((2, 0)), sig[None, :].repeat(2, axis=0))])  # (ends a final point)
        times, values = [tb], []  # the intervals after the first, recorded at once when the loop ends
        try:
            while True:
                st.t = tb
                st.events_done = False
                tick = st.next_tick
                if tb >= stop or tick is None or to_time(tick) != tb:
                    return
                if guard is not None:
                    guard.check()
                sig = self._hit(tick)
                st.events_done = True
                tb = min(stop, to_time(st.next_tick)) if st.next_tick is not None else stop
                times.append(tb)
                values.append(sig)
        finally:
            if values:
                sim.result.append_steps(np.array(times), np.array(values))

    def record_final(self, t: float, signals: np.ndarray) -> None:
        sim = self.sim
        sim.result.append(np.array([t]), sim.state.xc[None, :].copy(), signals[None, :])
        sim.state.final_point = True

    # ------------------------------------------------------------ one interval
    def interval(self, ta: float, tb: float) -> None:
        """Integrate ``[ta, tb]``; end it early at the first zero crossing (E1)."""
        sim = self.sim
        st, lay = sim.state, sim.layout
        if st.next_tick is not None and sim.unread_rates and sim.flat.clock.to_time(st.next_tick) < tb:
            self._interval_with_inner_hits(ta, tb)
            return
        data = sim.interval_data(ta, tb)
        times, xs, sig = sim.integrate(ta, tb, data)
        if lay.n_witness and tb > ta:
            engine = sim.engine
            g, _ = engine.witness(times, xs, data, with_rate=False)
            # node 0 is the interval's start, already seen (E7)
            j, signs = first_crossing(g[1:], st.signs, lay.witness_rising, lay.witness_falling)
            if j is not None:
                j += 1
                lo, x_lo = float(times[j - 1]), xs[j - 1]
                flow = engine.flow(lo, float(times[j]), x_lo, data)

                def guard_at(t: float) -> np.ndarray:
                    return engine.witness(np.array([t]), flow(t)[None, :], data, with_rate=False)[0][0]

                tol = sim.options.event_tol_s * max(1.0, abs(float(times[j])))
                guess = polynomial_guess(times, g, j, crossed(g[j], signs, lay.witness_rising, lay.witness_falling))
                t_star, _ = locate(
                    guard_at, lo, g[j - 1], float(times[j]), g[j], signs, lay.witness_rising, lay.witness_falling, tol,
                    guess=guess,
                )
                if tb - t_star <= tol:  # at the interval's end: the crossing belongs to that instant (E2)
                    t_star = tb
                if t_star < tb:
                    times, xs, sig = sim.integrate(ta, t_star, data)
                g_end, _ = engine.witness(times[-1:], xs[-1:], data, with_rate=False)
                fired = crossed(g_end[0], signs, lay.witness_rising, lay.witness_falling)
                if not fired.any():  # the re-integration landed a hair before: fire what was located
                    fired = crossed(guard_at(t_star), signs, lay.witness_rising, lay.witness_falling)
                st.signs = signs
                sim.accept(ta, t_star, data, times, xs, sig)
                st.pending = fired
                return
            st.signs = signs
        sim.accept(ta, tb, data, times, xs, sig)


_EMPTY = np.zeros(0)


def _close_all(opened: list[tuple[Any, Any]]) -> None:
    """Close handles in reverse order, each once; the first failure is raised at the end."""
    first: Optional[BaseException] = None
    while opened:
        close, handle = opened.pop()
        if close is None:
            continue
        try:
            close(handle)
        except BaseException as exc:  # noqa: BLE001 - every resource must get its close call
            first = first or exc
    if first is not None:
        raise first


def snapshot_context(initial: Context, layout: Layout, st: RunState) -> Context:
    """A :class:`Context` holding the run state ``st`` (values and schedule)."""
    ctx = initial.copy()
    ctx.time = st.t
    ctx._xc = [st.xc[sl].copy() for sl in layout.xc]
    ctx._xd = [st.xd[sl].copy() for sl in layout.xd]
    for i in range(len(layout.flat.leaves)):
        ctx._params[i] = {k: np.array(v, dtype=float) for k, v in layout.unpack_params(i, st.p[layout.params[i]]).items()}
    ctx.run_state = st.copy()
    return ctx


def simulate(
    diagram: Diagram,
    stop_time_s: Optional[float] = None,
    *,
    context: Optional[Context] = None,
    options: Optional[SimulationOptions] = None,
    **option_values: Any,
) -> SimulationResult:
    """Simulate ``diagram`` from the context's time to ``stop_time_s``.

    Parameters
    ----------
    diagram : Diagram
        A built diagram.
    stop_time_s : float
        End time [s]; events at ``stop_time_s`` are processed (``stop_time=`` is
        its deprecated name).
    context : Context, optional
        Initial values (default: the blocks' defaults at t = 0).
    options : SimulationOptions, optional
        Options; keyword arguments (``rtol=...``, ``engine=...``) override fields.

    Returns
    -------
    SimulationResult
    """
    renamed = renamed_keywords("simulate", option_values, {"stop_time": "stop_time_s", "path": "engine"})
    stop_time_s = required_value("simulate", "stop_time_s", stop_time_s, renamed)
    if "engine" in renamed:
        option_values["engine"] = renamed["engine"]
    base = options if options is not None else SimulationOptions()
    if not isinstance(base, SimulationOptions):
        raise ParameterError("options must be SimulationOptions", found=type(base).__name__)
    try:
        opts = base.with_(**option_values) if option_values else base
    except TypeError as exc:
        raise ParameterError("unknown simulation option", found=sorted(option_values), hint=str(exc)) from exc
    sim = Simulator(diagram, context, opts)
    try:
        return sim.advance_to(stop_time_s)
    finally:
        sim.close()


__all__ = ["Simulator", "NumericBackend", "simulate", "compiled_available", "check_time", "snapshot_context", "Fraction"]
