"""The paper's Fig. 9 sweep as a sweep target: cells ``(scheme, gamma, T, seed)``.

A cell is ``{"scheme": "pid" | "rc", "gamma": g, "T": T_s, "seed": s}`` (the cells
of :func:`blockrc.paper.sweep.fig9_cells`): one run of the case file's scheme with
knot span ``T`` [s] and the controller's model drawn for uncertainty level
``gamma`` with seed ``s`` (see :meth:`blockrc.robots.ArmParameters.with_uncertainty`).
Its metrics are those of :class:`blockrc.paper.runs.CaseRun`: ``max_error``,
``via_error`` [rad] and ``via_error_per_cycle``.

The diagram depends only on ``(scheme, T)``; the drawn model is a parameter of the
inverse-dynamics controller (``J``, ``m``, ``lc``, ``d``) and goes through the
context, so a worker builds each of the 2 x 7 diagrams of Fig. 9 once. The
results are identical to :func:`blockrc.paper.sweep.run_cell`, which rebuilds the
diagram for every run (a test checks this).
"""

from __future__ import annotations

from dataclasses import asdict
from typing import Any, Hashable, Optional, cast

from ..errors import ParameterError
from ..framework.context import Context
from ..robots.blocks import InverseDynamicsController
from ..simulation import SimulationOptions, SimulationResult
from ..sweep.cells import Cell
from ..sweep.target import Prepared, SweepTarget
from .case import PaperCase
from .metrics import measure, reference_spline
from .runs import PAPER_OPTIONS, CaseRun, build_scheme
from .sweep import CELL_KEYS, check_scheme

#: Controller parameters that carry the drawn model.
MODEL_PARAMETERS = ("J", "m", "lc", "d")


class PaperTarget(SweepTarget):
    """Sweep target of the paper's case (see the module docstring).

    Parameters
    ----------
    case : PaperCase, optional
        The case (default: the case file). ``cycles`` etc. come from it.
    options : SimulationOptions, optional
        Simulation options of every run (default:
        :data:`~blockrc.paper.runs.PAPER_OPTIONS`, those of :func:`~blockrc.paper.runs.run_case`).
    """

    def __init__(self, case: Optional[PaperCase] = None, options: Optional[SimulationOptions] = None) -> None:
        self.case = case or PaperCase.from_file()
        self.options = options or PAPER_OPTIONS

    def describe(self) -> dict[str, Any]:
        c = self.case
        return {
            "kind": "paper",
            "case": {
                "via_points": c.via_points.tolist(), "degree": c.degree, "fir_r": c.fir_r, "cycles": c.cycles,
                "rc_on_cycle": c.rc_on_cycle, "kp": c.kp, "plant": asdict(c.plant),
            },
            "options": asdict(self.options),
        }

    def validate(self, cell: Cell) -> None:
        missing = [n for n in CELL_KEYS if n not in cell]
        if missing:
            raise ParameterError("a paper cell needs scheme, gamma, T and seed", parameter=missing[0],
                                 found=sorted(cell))
        check_scheme(cell["scheme"])
        if not 0 <= cell["gamma"] < 1:
            raise ParameterError("gamma must be in [0, 1)", parameter="gamma", found=cell["gamma"])

    def structure_key(self, cell: Cell) -> Hashable:
        return (cell["scheme"], float(cell["T"]))

    def prepare(self, structure: Hashable) -> Prepared:
        scheme, span = cast(tuple[str, float], structure)  # the key of structure_key
        case = self.case.with_knot_span(span)
        diagram = build_scheme(case, scheme, 0.0, 0)
        controllers = [leaf.path for leaf in diagram.flat.leaves if isinstance(leaf.block, InverseDynamicsController)]
        if len(controllers) != 1:
            raise ParameterError("the scheme must have exactly one inverse-dynamics controller",
                                 block=diagram.name, found=controllers)
        return Prepared(diagram, case=case, controller=controllers[0], reference=reference_spline(case))

    def context_for(self, prepared: Any, cell: Cell) -> Context:
        model = prepared.case.plant.with_uncertainty(cell["gamma"], int(cell["seed"]))
        context = prepared.diagram.create_context()
        for name in MODEL_PARAMETERS:
            context.set_parameter(prepared.controller, name, getattr(model, name))
        return context

    def stop_time(self, prepared: Any) -> float:
        return float(prepared.case.cycles * prepared.case.period_s)

    def measure(self, prepared: Any, cell: Cell, result: SimulationResult) -> dict[str, Any]:
        run = CaseRun(cell["scheme"], cell["gamma"], int(cell["seed"]), prepared.case.knot_span_s,
                      measure(result, prepared.case, reference=prepared.reference))
        row = run.to_dict()
        return {k: v for k, v in row.items() if k not in ("scheme", "gamma", "seed", "T")}
