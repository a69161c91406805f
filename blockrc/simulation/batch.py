"""Several runs of one diagram in lock-step, one compiled integrator call per interval.

Runs of one diagram that differ only in their context (parameters, initial
states) share their event instants and integration intervals: the scheduler's
breaks depend on sample times and delays, not on values. :func:`simulate_batch`
advances them together and integrates each interval of all runs with one call of
the integrator mapped over the runs (``casadi.Function.map``), so the Python work
per interval is shared. Each run is integrated exactly as it would be alone: the
results equal :func:`~blockrc.simulation.simulator.simulate`'s, number for number.
"""

from __future__ import annotations

from typing import Any, Optional, Sequence

import numpy as np

from ..deprecation import no_other_keywords, renamed_keywords, required_value
from ..errors import DiagramError, ParameterError, SimulationError
from ..framework.context import Context
from ..framework.diagram import Diagram
from .block_functions import quiet_numpy
from .engines import CompiledEngine
from .options import SimulationOptions
from .result import SimulationResult
from .interrupts import InterruptGuard
from .simulator import Simulator, check_time


def simulate_batch(
    diagram: Diagram,
    stop_time_s: Optional[float] = None,
    contexts: Optional[Sequence[Context]] = None,
    options: Optional[SimulationOptions] = None,
    **deprecated: Any,
) -> list[SimulationResult]:
    """Simulate ``diagram`` once per context, all runs in one batch.

    Parameters
    ----------
    diagram : Diagram
        A built diagram whose continuous part is symbolic (the compiled path).
    stop_time_s : float
        End time [s], as in :func:`~blockrc.simulation.simulator.simulate`
        (``stop_time=`` is its deprecated name).
    contexts : sequence of Context
        One per run, from ``diagram.create_context()``; all at the same start time.
    options : SimulationOptions, optional
        Shared by all runs.

    Returns
    -------
    list of SimulationResult
        In the order of ``contexts``. If a run fails, the
        :class:`~blockrc.errors.SimulationError` names its index and carries the
        results of all runs so far in ``partial_result`` (a list).
    """
    if not isinstance(diagram, Diagram):
        raise DiagramError("simulate_batch needs a built Diagram", expected="Diagram", found=type(diagram).__name__)
    renamed = renamed_keywords("simulate_batch", deprecated, {"stop_time": "stop_time_s"})
    no_other_keywords("simulate_batch", deprecated)
    stop = check_time(required_value("simulate_batch", "stop_time_s", stop_time_s, renamed), "stop_time_s")
    if options is not None and not isinstance(options, SimulationOptions):
        raise ParameterError("options must be SimulationOptions", parameter="options", found=type(options).__name__)
    options = (options or SimulationOptions()).with_(engine="compiled")
    if contexts is None or isinstance(contexts, (str, bytes, np.ndarray)) or not hasattr(contexts, "__iter__"):
        raise ParameterError("contexts must be a sequence of Context", parameter="contexts",
                             expected="[diagram.create_context(), ...]", found=type(contexts).__name__)
    contexts = list(contexts)
    for k, ctx in enumerate(contexts):
        if not isinstance(ctx, Context):
            raise ParameterError("contexts must be a sequence of Context", parameter=f"contexts[{k}]",
                                 expected="diagram.create_context()", found=type(ctx).__name__)
    if not contexts:
        return []
    if len({float(ctx.time) for ctx in contexts}) > 1:
        raise SimulationError(
            "the runs of a batch must start at the same time",
            expected="one start time", found=sorted({ctx.time for ctx in contexts}),
        )
    if options.whole_run:
        return _unrolled_batch(diagram, contexts, options, stop)
    sims = [Simulator(diagram, ctx, options) for ctx in contexts]
    sims[0].check_length(stop)
    if sims[0].has_events:  # state and time events move each run's instants: run them one by one
        return _one_by_one(sims, stop)
    engine = sims[0].engine
    assert isinstance(engine, CompiledEngine)
    for sim in sims:
        sim.initialize()
    index = 0
    guard, quiet = InterruptGuard(), quiet_numpy()
    try:
        guard.__enter__()
        quiet.__enter__()
        while True:
            guard.check()
            spans = []
            for index, sim in enumerate(sims):
                spans.append(sim.next_interval(stop))
            if spans[0] is None:
                break
            if any(span != spans[0] for span in spans):
                raise SimulationError(
                    "the runs of a batch left lock-step", found=f"intervals {spans[0]} and others",
                    hint="batch only contexts of one diagram that differ in values, not in timing",
                )
            ta, tb = spans[0]
            data = [sim.interval_data(ta, tb) for sim in sims]
            intervals = engine.integrate_batch(
                ta, tb, _columns([s.state.xc for s in sims]), *(_columns([d[k] for d in data]) for k in range(5))
            )
            for index, (sim, d, (times, xs, sig)) in enumerate(zip(sims, data, intervals)):
                sim.accept(ta, tb, d, times, xs, sig)
    except (SimulationError, KeyboardInterrupt) as exc:
        if isinstance(exc, SimulationError):
            exc.context.setdefault("run", index)
        exc.partial_result = [sim.result for sim in sims]  # type: ignore[union-attr]
        raise
    finally:
        quiet.__exit__(None, None, None)
        guard.__exit__(None, None, None)
        for sim in sims:
            sim.close()
    return [sim.result for sim in sims]


def _one_by_one(sims: list[Simulator], stop: float) -> list[SimulationResult]:
    done: list[SimulationResult] = []
    for index, sim in enumerate(sims):
        try:
            with sim:
                done.append(sim.advance_to(stop))
        except SimulationError as exc:
            exc.context.setdefault("run", index)
            exc.partial_result = done + [sim.result]
            raise
    return done


def _unrolled_batch(
    diagram: Diagram, contexts: Sequence[Context], options: SimulationOptions, stop: float,
) -> list[SimulationResult]:
    """whole_run=True: one call of the whole-run function mapped over the runs.

    The run reads each context as it is (it is not changed) and computes its
    own start-up, so one simulator serves the whole batch.
    """
    from .unrolled import raise_if_not_unrollable, unrolled_run

    sim = Simulator(diagram, contexts[0], options)
    raise_if_not_unrollable(sim)
    run = unrolled_run(sim, stop)
    per_run = [run.arguments(ctx) for ctx in contexts]
    out = run.evaluate(*[_columns([values[k] for values in per_run]) for k in range(4)])
    nx, ns, k = sim.layout.nx, len(run.record_rows), len(run.times)
    results: list[SimulationResult] = []
    for i in range(len(contexts)):
        result = SimulationResult(sim.flat, sim.layout)
        result.engine, result.recorded = sim.result.engine, sim.result.recorded
        try:
            run.fill(result, out[0][:, i * k : (i + 1) * k].reshape(nx, k), out[1][:, i * k : (i + 1) * k].reshape(ns, k))
        except SimulationError as exc:
            exc.context.setdefault("run", i)
            exc.partial_result = results + [result]
            raise
        results.append(result)
    return results


def _columns(parts: Sequence[Any]) -> np.ndarray:
    """One column per run (an empty vector gives a 0 x n array)."""
    return np.column_stack(parts) if parts[0].size else np.zeros((0, len(parts)))
