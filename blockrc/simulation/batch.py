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

from typing import Optional, Sequence

import numpy as np

from ..errors import SimulationError
from ..framework.context import Context
from ..framework.diagram import Diagram
from .engines import CompiledEngine
from .options import SimulationOptions
from .result import SimulationResult
from .simulator import Simulator


def simulate_batch(
    diagram: Diagram,
    stop_time: float,
    contexts: Sequence[Context],
    options: Optional[SimulationOptions] = None,
) -> list[SimulationResult]:
    """Simulate ``diagram`` once per context, all runs in one batch.

    Parameters
    ----------
    diagram : Diagram
        A built diagram whose continuous part is symbolic (the compiled path).
    stop_time : float
        End time [s], as in :func:`~blockrc.simulation.simulator.simulate`.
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
    options = (options or SimulationOptions()).with_(path="compiled")
    if not contexts:
        return []
    if len({ctx.time for ctx in contexts}) != 1:
        raise SimulationError(
            "the runs of a batch must start at the same time",
            expected="one start time", found=sorted({ctx.time for ctx in contexts}),
        )
    if options.method == "rk4":
        return _unrolled_batch(diagram, contexts, options, float(stop_time))
    sims = [Simulator(diagram, ctx, options) for ctx in contexts]
    engine = sims[0].engine
    assert isinstance(engine, CompiledEngine)
    for sim in sims:
        sim._initialize()
        sim._initialized = True
    stop = float(stop_time)
    index = 0
    try:
        while True:
            spans = []
            for index, sim in enumerate(sims):
                spans.append(sim._next_interval(stop))
            if spans[0] is None:
                break
            if any(span != spans[0] for span in spans):
                raise SimulationError(
                    "the runs of a batch left lock-step", found=f"intervals {spans[0]} and others",
                    hint="batch only contexts of one diagram that differ in values, not in timing",
                )
            ta, tb = spans[0]
            hists = [sim._history_vector(ta, tb) for sim in sims]
            intervals = engine.integrate_batch(
                ta, tb, _columns([s._xc for s in sims]), _columns([s._held for s in sims]), _columns(hists),
                _columns([s._p for s in sims]), _columns([s._ext for s in sims]),
            )
            for index, (sim, hist, (times, xs, sig)) in enumerate(zip(sims, hists, intervals)):
                sim._accept(ta, tb, hist, times, xs, sig)
    except SimulationError as exc:
        exc.context.setdefault("run", index)
        exc.partial_result = [sim.result for sim in sims]
        raise
    return [sim.result for sim in sims]


def _unrolled_batch(
    diagram: Diagram, contexts: Sequence[Context], options: SimulationOptions, stop: float,
) -> list[SimulationResult]:
    """method='rk4': one call of the whole-run function mapped over the runs.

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


def _columns(parts: list[np.ndarray]) -> np.ndarray:
    """One column per run (an empty vector gives a 0 x n array)."""
    return np.column_stack(parts) if parts[0].size else np.zeros((0, len(parts)))
