"""The hybrid scheduler: exact discrete events, accurate continuous intervals.

One run advances event to event. At each sample instant (an exact integer tick,
see :class:`~blockrc.framework.sample_time.TickClock`) the periodic blocks that hit
are evaluated and updated in Python; between instants the continuous part is
integrated by an engine (compiled or interpreted) over intervals that also end at
the breakpoints of delayed inputs. The semantics are written in
``docs/semantics.md``.
"""

from __future__ import annotations

import bisect
import weakref
from fractions import Fraction
from typing import Any, Optional, Union

import numpy as np

from ..errors import NonFiniteValueError, SimulationError, SolverError
from ..framework.context import Context
from ..framework.diagram import Diagram
from ..framework.layout import Layout
from ..framework.sample_time import to_fraction
from .engines import CompiledEngine, InterpretedEngine
from .evaluation import FusedSystem, NumericSystem
from .history import HistoryTrack, fit
from .options import SimulationOptions
from .recording import recorded_signals
from .result import SimulationResult

#: Derived, immutable artefacts per diagram (numeric functions, fused graphs).
_CACHE: "weakref.WeakKeyDictionary[Diagram, dict[Any, Any]]" = weakref.WeakKeyDictionary()


def _cached(diagram: Diagram, key: Any, make: Any) -> Any:
    store = _CACHE.setdefault(diagram, {})
    if key not in store:
        store[key] = make()
    return store[key]


def compiled_available(diagram: Diagram) -> bool:
    """Whether every non-periodic leaf is symbolic (so the compiled path applies)."""
    return all(leaf.block.symbolic for leaf in diagram.flat.leaves if not leaf.is_periodic)


class Simulator:
    """Advances one context of a diagram through time.

    Parameters
    ----------
    diagram : Diagram
        The built diagram.
    context : Context, optional
        Initial values; default ``diagram.create_context()``. The simulator works
        on its own copy, so the caller's context is never changed.
    options : SimulationOptions, optional
        Tolerances, path, nodes per interval, ...

    Examples
    --------
    >>> sim = Simulator(diagram)        # doctest: +SKIP
    >>> sim.advance_to(1.0); sim.advance_to(2.0)   # doctest: +SKIP
    >>> sim.result["plant.y"]           # doctest: +SKIP
    """

    def __init__(self, diagram: Diagram, context: Optional[Context] = None, options: Optional[SimulationOptions] = None) -> None:
        self.diagram = diagram
        self.options = options = options or SimulationOptions()
        flat = self.flat = diagram.flat
        self.layout = lay = _cached(diagram, ("layout", options.nodes), lambda: Layout(flat, options.nodes))
        self.context = (context or diagram.create_context()).copy()
        self.numeric: NumericSystem = _cached(diagram, ("numeric", options.nodes), lambda: NumericSystem(flat, lay))
        path = options.path
        if path == "auto":
            path = "compiled" if compiled_available(diagram) else "interpreted"
        if path == "compiled":
            if not compiled_available(diagram):
                bad = [leaf.path for leaf in flat.leaves if not leaf.block.symbolic and not leaf.is_periodic]
                raise SimulationError(
                    "the compiled path needs every continuous block to be symbolic",
                    found=f"non-symbolic: {bad[:5]}",
                    hint="use path='interpreted' or 'auto'",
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
        # events are fused when every periodic block is symbolic too (else block by block in Python)
        self._fused_events = self.fused is not None and all(leaf.block.symbolic for leaf in flat.leaves)
        self.result = SimulationResult(flat, lay)
        self.result.engine = self.engine.name
        self.result.recorded = recorded_signals(flat, options.record)
        self._initialized = False

    # ------------------------------------------------------------ public
    @property
    def time(self) -> float:
        """Current simulation time [s]."""
        return self._t if self._initialized else self.context.time

    def advance_to(self, stop_time: float) -> SimulationResult:
        """Simulate up to ``stop_time`` (inclusive of events at ``stop_time``)."""
        if self.options.method == "rk4":
            return self._advance_unrolled(float(stop_time))
        if not self._initialized:
            self._initialize()
        stop = float(stop_time)
        try:
            self._run(stop)
        except SimulationError as exc:
            exc.partial_result = self.result
            raise
        return self.result

    def _advance_unrolled(self, stop: float) -> SimulationResult:
        """method='rk4': the whole run is one call of a compiled function."""
        from .unrolled import raise_if_not_unrollable, unrolled_run

        if self._initialized:
            raise SimulationError(
                "a method='rk4' run is compiled from its start to its stop time: call advance_to once",
                found=f"second advance_to({stop!r}) at t = {self._t!r}",
                hint="simulate to the final time in one call, or use method='bdf'",
            )
        raise_if_not_unrollable(self)
        run = unrolled_run(self, stop)
        out = run.evaluate(*run.arguments(self.context))  # the run computes its own start-up
        self._t, self._initialized = float(self.context.time), True
        self._fill_unrolled(run, *out)
        return self.result

    def _fill_unrolled(self, run: Any, xs: np.ndarray, sig: np.ndarray, xc: np.ndarray, xd: np.ndarray, held: np.ndarray) -> None:
        run.fill(self.result, xs, sig)  # one piece per interval, as recorded by the scheduler
        self._xc, self._xdv, self._held = xc.reshape(-1), xd.reshape(-1), held.reshape(-1)
        self._t = float(run.times[-1]) if run.times.size else self._t

    # ------------------------------------------------------------ set-up
    def _initialize(self) -> None:
        ctx, lay, flat = self.context, self.layout, self.flat
        self._t = float(ctx.time)
        self._xc = np.concatenate([np.asarray(x, float) for x in ctx._xc]) if ctx._xc else np.zeros(0)
        self._xdv = np.concatenate([np.asarray(x, float).reshape(-1) for x in ctx._xd]) if ctx._xd else np.zeros(0)
        self._p = np.concatenate([lay.pack_params(i, ctx._params[i]) for i in range(len(flat.leaves))]) if flat.leaves else np.zeros(0)
        self._ext = np.zeros(lay.n_external)
        for name, sl in lay.external.items():
            self._ext[sl] = ctx.fixed_input(name)
        self._held = np.zeros(lay.n_held)
        self._init_held()
        clock = flat.clock
        if flat.rates:  # the first instant at or after the start where some rate hits
            start = clock.ticks_at_or_after(to_fraction(self._t))
            self._next_tick: Optional[int] = min(clock.next_hit(r, start) for r in range(len(flat.rates)))
        else:
            self._next_tick = None
        delays = [slot.spec.delay_s for slot in lay.delays]
        self._max_interval = self.options.max_interval_s or min(delays + [1.0])
        self._tracks = [HistoryTrack(slot.width, lay.nodes, slot.spec.initial_history) for slot in lay.delays]
        self._breaks: list[float] = []
        for slot, track in zip(lay.delays, self._tracks):
            tau = slot.spec.delay_s
            a0 = self._t - tau
            cuts = sorted({a0, self._t, *[b for b in slot.spec.history_breakpoints if a0 < b < self._t]})
            edges = [cuts[0]]
            for b in cuts[1:]:
                n = max(1, int(np.ceil((b - edges[-1]) / self._max_interval - 1e-9)))
                start = edges[-1]
                edges += [start + (b - start) * (k + 1) / n for k in range(n)]
            for a, b in zip(edges[:-1], edges[1:]):
                track.add_initial(a, b)
                self._add_break(b + tau)
        self._final_point = False
        self._initialized = True

    def _init_held(self) -> None:
        """Outputs of periodic blocks before their first hit: inputs taken as zero."""
        lay, flat = self.layout, self.flat
        for leaf in flat.leaves:
            if not leaf.is_periodic:
                continue
            num = self.numeric.leaves[leaf.index]
            u = [np.zeros(w) for w in leaf.input_widths] + [
                np.zeros(leaf.input_widths[d.port_index]) for d in leaf.block.delayed_inputs
            ]
            for j, sid in enumerate(leaf.output_signals):
                self._held[lay.held[sid]] = num.output(
                    j, self._t, np.zeros(0), self._xdv[lay.xd[leaf.index]], u, self._p[lay.params[leaf.index]]
                )

    def _add_break(self, t: float) -> None:
        bisect.insort(self._breaks, t)

    # ------------------------------------------------------------ main loop
    def _run(self, stop: float) -> None:
        while (span := self._next_interval(stop)) is not None:
            self._interval(*span)

    def _next_interval(self, stop: float) -> Optional[tuple[float, float]]:
        """Process the events due now; the next interval to integrate, or None at ``stop``."""
        clock = self.flat.clock
        t = self._t
        event_signals = None
        if self._next_tick is not None and clock.to_time(self._next_tick) <= t:
            event_signals = self._events(self._next_tick)
        if t >= stop:
            if event_signals is not None:  # record the values just after the final event
                self._record_final(t, event_signals)
            return None
        tb = stop
        if self._next_tick is not None:
            tb = min(tb, clock.to_time(self._next_tick))
        tol = 1e-12 * max(1.0, abs(t))
        while self._breaks and self._breaks[0] <= t + tol:
            self._breaks.pop(0)
        if self._breaks and self._breaks[0] < tb - tol:
            tb = self._breaks[0]
        if tb - t > self._max_interval * (1 + 1e-12):
            tb = t + self._max_interval
        return t, tb

    def _record_final(self, t: float, signals: np.ndarray) -> None:
        self.result.append(np.array([t]), self._xc[None, :].copy(), signals[None, :])
        self._final_point = True

    def _history_vector(self, ta: float, tb: float) -> np.ndarray:
        hist = np.zeros(self.layout.n_history)
        for slot, track in zip(self.layout.delays, self._tracks):
            hist[slot.history] = track.parameter_vector(0.5 * (ta + tb) - slot.spec.delay_s)
        return hist

    def _xd_list(self) -> list[np.ndarray]:
        return [self._xdv[sl] for sl in self.layout.xd]

    def _events(self, tick: int) -> np.ndarray:
        flat, clock = self.flat, self.flat.clock
        t = clock.to_time(tick)
        hitting = frozenset(r for r in range(len(flat.rates)) if clock.hits(r, tick))
        sig = self._event_values(t, hitting, self._history_vector(t, t))
        self.result.events.append(t)
        self._next_tick = min(clock.next_hit(r, tick + 1) for r in range(len(flat.rates)))
        return sig

    def _event_values(self, t: float, hitting: frozenset[int], hist: np.ndarray) -> np.ndarray:
        """Evaluate and update the blocks of the rates ``hitting`` at ``t``; the signals."""
        sig = None
        if self._fused_events:
            assert isinstance(self.engine, CompiledEngine)
            out = self.engine.event_function(hitting)(t, self._xc, self._xdv, self._held, hist, self._p, self._ext)
            sig, xd, held = (np.asarray(v).reshape(-1) for v in out)
            if np.all(np.isfinite(sig)) and np.all(np.isfinite(xd)):
                self._xdv, self._held = xd, held
            else:
                sig = None  # evaluate block by block: names the block that produced NaN
        if sig is None:
            sig = self._events_numeric(t, hitting, hist)
        return sig

    def _events_numeric(self, t: float, hitting: frozenset[int], hist: np.ndarray) -> np.ndarray:
        flat, lay = self.flat, self.layout
        xd = self._xd_list()
        sig = self.numeric.signals(t, self._xc, xd, self._held, hist, self._p, self._ext, set(hitting))
        new_xd = {}
        for leaf in flat.leaves:
            if leaf.rate in hitting and leaf.block.update_callback is not None:
                u = self.numeric.leaf_inputs(leaf.index, t, sig, hist)
                new_xd[leaf.index] = self.numeric.leaves[leaf.index].update(
                    t, np.zeros(0), xd[leaf.index], u, self._p[lay.params[leaf.index]]
                )
        xdv = self._xdv.copy()
        for i, x in new_xd.items():
            xdv[lay.xd[i]] = x
        self._xdv = xdv
        return sig

    def _interval(self, ta: float, tb: float) -> None:
        hist = self._history_vector(ta, tb)
        try:
            times, xs, sig = self.engine.integrate(ta, tb, self._xc, self._held, hist, self._p, self._ext)
        except SolverError:
            self._diagnose(ta, tb, hist)
            raise
        self._accept(ta, tb, hist, times, xs, sig)

    def _accept(self, ta: float, tb: float, hist: np.ndarray, times: np.ndarray, xs: np.ndarray, sig: np.ndarray) -> None:
        """Record an integrated interval and move the run to its end."""
        lay = self.layout
        if not (np.all(np.isfinite(sig)) and np.all(np.isfinite(xs))):
            self._diagnose(ta, tb, hist)
            raise NonFiniteValueError("a signal became NaN or infinite", time=f"in [{ta!r}, {tb!r}] s")
        if self._final_point:  # the next interval starts with the same values
            self.result.drop_last()
            self._final_point = False
        self.result.append(times, xs, sig)
        self._xc = xs[-1].copy()
        self._t = tb
        for slot, track in zip(lay.delays, self._tracks):
            sid = self.flat.leaves[slot.leaf].input_signals[slot.spec.port_index]
            track.add(ta, tb, fit(sig[:, lay.signal[sid]]))
            self._add_break(tb + slot.spec.delay_s)
            track.forget_before(tb - 2 * slot.spec.delay_s)

    def _diagnose(self, ta: float, tb: float, hist: np.ndarray) -> None:
        """Re-run the interval block by block to name the block that produced NaN."""
        probe = InterpretedEngine(self.numeric, self.layout, self.options.with_(rtol=1e-6, atol=1e-8, method="RK45"))
        try:
            probe.integrate(ta, tb, self._xc, self._held, hist, self._p, self._ext, self._xd_list())
        except NonFiniteValueError:
            raise
        except (SimulationError, ValueError, ArithmeticError):
            return


def simulate(
    diagram: Diagram,
    stop_time: float,
    *,
    context: Optional[Context] = None,
    options: Optional[SimulationOptions] = None,
    **option_values: Any,
) -> SimulationResult:
    """Simulate ``diagram`` from the context's time to ``stop_time``.

    Parameters
    ----------
    diagram : Diagram
        A built diagram.
    stop_time : float
        End time [s]; events at ``stop_time`` are processed.
    context : Context, optional
        Initial values (default: the blocks' defaults at t = 0).
    options : SimulationOptions, optional
        Options; keyword arguments (``rtol=...``, ``path=...``) override fields.

    Returns
    -------
    SimulationResult
    """
    options = (options or SimulationOptions()).with_(**option_values) if option_values else (options or SimulationOptions())
    return Simulator(diagram, context, options).advance_to(stop_time)


__all__ = ["Simulator", "simulate", "compiled_available", "Fraction"]
