"""Running several contexts of one diagram: one compiled batch call when the engine has it.

:func:`simulate_contexts` is the single place where a sweep runs its
simulations. When :func:`blockrc.simulation.simulate_batch` exists it passes
the whole group to it (one compiled call for all contexts); otherwise it runs
the contexts one after the other through :func:`blockrc.simulation.simulate`.
Either way each context gets its own :class:`~blockrc.simulation.SimulationResult`
and the results are the same as single runs.
"""

from __future__ import annotations

from typing import Any, Callable, Optional, Sequence

from .. import simulation
from ..framework.context import Context
from ..framework.diagram import Diagram
from ..simulation import SimulationOptions, SimulationResult


def batch_function() -> Optional[Callable[..., Any]]:
    """``blockrc.simulation.simulate_batch`` if the engine provides it, else ``None``."""
    return getattr(simulation, "simulate_batch", None)


def batches_on(diagram: Diagram, options: SimulationOptions) -> bool:
    """Whether runs of ``diagram`` can be batched: the compiled path applies and is not switched off."""
    return options.path != "interpreted" and simulation.compiled_available(diagram)


def simulate_contexts(
    diagram: Diagram, stop_time: float, contexts: Sequence[Context], options: SimulationOptions,
    use_batch: bool = True,
) -> list[SimulationResult]:
    """Simulate every context of ``diagram`` to ``stop_time``.

    Parameters
    ----------
    diagram : Diagram
        The diagram all contexts belong to.
    stop_time : float
        End time [s].
    contexts : sequence of Context
        One per run.
    options : SimulationOptions
        The same for every run.
    use_batch : bool
        Use ``simulate_batch`` when it is available and the diagram runs on the
        compiled path (:func:`batches_on`); ``False``: always one by one.

    Returns
    -------
    list of SimulationResult
        In the order of ``contexts``.
    """
    batch = batch_function() if use_batch and batches_on(diagram, options) else None
    if batch is not None and len(contexts) > 1:
        return list(batch(diagram, stop_time, list(contexts), options))
    return [simulation.simulate(diagram, stop_time, context=c, options=options) for c in contexts]
