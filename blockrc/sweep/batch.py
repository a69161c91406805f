"""Running several contexts of one diagram: one compiled batch call where it applies.

:func:`simulate_contexts` is the single place where a sweep runs its
simulations. When the diagram runs on the compiled engine it passes the whole
group to :func:`blockrc.simulation.simulate_batch` (one compiled call for all
contexts); otherwise it runs the contexts one after the other through
:func:`blockrc.simulation.simulate`. Either way each context gets its own
:class:`~blockrc.simulation.SimulationResult` and the results are the same as
single runs.
"""

from __future__ import annotations

from typing import Sequence

from .. import simulation
from ..framework.context import Context
from ..framework.diagram import Diagram
from ..simulation import SimulationOptions, SimulationResult


def batches_on(diagram: Diagram, options: SimulationOptions) -> bool:
    """Whether runs of ``diagram`` can be batched: the compiled engine applies and is not switched off."""
    return options.engine != "interpreted" and simulation.compiled_available(diagram)


def simulate_contexts(
    diagram: Diagram, stop_time_s: float, contexts: Sequence[Context], options: SimulationOptions,
    use_batch: bool = True,
) -> list[SimulationResult]:
    """Simulate every context of ``diagram`` to ``stop_time_s``.

    Parameters
    ----------
    diagram : Diagram
        The diagram all contexts belong to.
    stop_time_s : float
        End time [s].
    contexts : sequence of Context
        One per run.
    options : SimulationOptions
        The same for every run.
    use_batch : bool
        Use ``simulate_batch`` when the diagram runs on the compiled engine
        (:func:`batches_on`); ``False``: always one by one.

    Returns
    -------
    list of SimulationResult
        In the order of ``contexts``.
    """
    if use_batch and len(contexts) > 1 and batches_on(diagram, options):
        return list(simulation.simulate_batch(diagram, stop_time_s, list(contexts), options))
    return [simulation.simulate(diagram, stop_time_s, context=c, options=options) for c in contexts]
