"""The paper's Fig. 9 sweep as a sweep target: cells ``(scheme, gamma, T, seed)``.

A cell is ``{"scheme": "pid" | "rc", "gamma": g, "T": T_s, "seed": s}``: one run of
the case file's scheme with knot span ``T`` [s] and the controller's model drawn
for uncertainty level ``gamma`` with seed ``s`` (see
:meth:`blockrc.robots.ArmParameters.with_uncertainty`). Its metrics are those of
:class:`blockrc.paper.runs.CaseRun`: ``max_error``, ``via_error`` [rad] and
``via_error_per_cycle``.

The diagram depends only on ``(scheme, T)``; the drawn model is a parameter of the
inverse-dynamics controller (``J``, ``m``, ``lc``, ``d``) and goes through the
context, so a worker builds each of the 2 x 7 diagrams of Fig. 9 once. The
results are identical to :func:`blockrc.paper.runs.run_case`, which rebuilds the
diagram for every run (a test checks this).
"""

from __future__ import annotations

from dataclasses import asdict
from typing import Any, Hashable, Optional, Sequence

from ..errors import ParameterError
from ..framework.context import Context
from ..paper import PaperCase
from ..paper.metrics import measure, reference_spline
from ..paper import runs as paper_runs
from ..paper.runs import CaseRun, build_scheme
from ..robots.blocks import InverseDynamicsController
from ..simulation import SimulationOptions, SimulationResult
from .cells import Cell
from .space import ParameterGrid
from .target import Prepared, SweepTarget

SCHEMES = ("pid", "rc")

#: Controller parameters that carry the drawn model.
MODEL_PARAMETERS = ("J", "m", "lc", "d")


def fig9_cells(
    case: Optional[PaperCase] = None,
    gammas: Optional[Sequence[float]] = None,
    knot_spans: Optional[Sequence[float]] = None,
    draws: Optional[int] = None,
    schemes: Sequence[str] = SCHEMES,
) -> ParameterGrid:
    """The Fig. 9 grid: schemes x T x gamma x seeds ``0 .. draws - 1``.

    Parameters
    ----------
    case : PaperCase, optional
        The case (default: the case file); its ``sweep_gamma``, ``sweep_T`` and
        ``sweep_draws`` are the defaults of the next three arguments.
    gammas : sequence of float, optional
        Uncertainty levels.
    knot_spans : sequence of float, optional
        Knot spans ``T`` [s].
    draws : int, optional
        Random draws (seeds) per ``(gamma, T)``.
    schemes : sequence of {"pid", "rc"}
        The schemes.

    Returns
    -------
    ParameterGrid
        Ordered scheme, T, gamma, seed (the structure ``(scheme, T)`` outermost).

    Examples
    --------
    >>> len(fig9_cells())
    770
    """
    case = case or PaperCase.from_file()
    for scheme in schemes:
        _check_scheme(scheme)
    draws = case.sweep_draws if draws is None else int(draws)
    if draws < 1:
        raise ParameterError("the sweep needs at least one draw per cell", parameter="draws", found=draws)
    return ParameterGrid({
        "scheme": list(schemes),
        "T": list(case.sweep_T if knot_spans is None else knot_spans),
        "gamma": list(case.sweep_gamma if gammas is None else gammas),
        "seed": list(range(draws)),
    })


def _check_scheme(scheme: Any) -> None:
    if scheme not in SCHEMES:
        raise ParameterError("unknown scheme", parameter="scheme", expected="'pid' or 'rc'", found=repr(scheme))


def case_with_span(case: PaperCase, knot_span_s: float) -> PaperCase:
    """The case with knot span ``T`` (period ``N T``, same via-points and cycles)."""
    with_knot_span = getattr(case, "with_knot_span", None)
    if with_knot_span is not None:
        return with_knot_span(knot_span_s)  # type: ignore[no-any-return]
    if not knot_span_s > 0:
        raise ParameterError("the knot span must be positive", parameter="T", found=knot_span_s)
    return case.with_(knot_span_s=float(knot_span_s))


def paper_options() -> SimulationOptions:
    """The simulation options of :func:`~blockrc.paper.runs.run_case` (``PAPER_OPTIONS`` when defined)."""
    return getattr(paper_runs, "PAPER_OPTIONS", None) or SimulationOptions()


def run_paper_cell(cell: Cell, case: Optional[PaperCase] = None,
                   options: Optional[SimulationOptions] = None) -> dict[str, Any]:
    """One cell the reference way: :func:`blockrc.paper.sweep.run_cell` (a new diagram per run).

    The sweep target is checked against it; returns the cell plus ``max_error``,
    ``via_error`` and ``via_error_per_cycle``.
    """
    from ..paper.sweep import run_cell

    return run_cell(dict(cell), case, options)


class PaperTarget(SweepTarget):
    """Sweep target of the paper's case (see the module docstring).

    Parameters
    ----------
    case : PaperCase, optional
        The case (default: the case file). ``cycles`` etc. come from it.
    options : SimulationOptions, optional
        Simulation options of every run (default: those of
        :func:`~blockrc.paper.runs.run_case`, :func:`paper_options`).
    """

    def __init__(self, case: Optional[PaperCase] = None, options: Optional[SimulationOptions] = None) -> None:
        self.case = case or PaperCase.from_file()
        self.options = options or paper_options()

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
        missing = [n for n in ("scheme", "gamma", "T", "seed") if n not in cell]
        if missing:
            raise ParameterError("a paper cell needs scheme, gamma, T and seed", parameter=missing[0],
                                 found=sorted(cell))
        _check_scheme(cell["scheme"])
        if not 0 <= cell["gamma"] < 1:
            raise ParameterError("gamma must be in [0, 1)", parameter="gamma", found=cell["gamma"])

    def structure_key(self, cell: Cell) -> Hashable:
        return (cell["scheme"], float(cell["T"]))

    def prepare(self, structure: Hashable) -> Prepared:
        scheme, span = structure  # type: ignore[misc]
        case = case_with_span(self.case, span)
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
