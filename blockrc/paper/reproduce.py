"""``blockrc paper``: run the case file's runs, write results.json, figures, report.md.

:func:`reproduce` does, in order:

1. the table of cases: gamma in {0, 0.1, 0.5}, seeds 0-4, both schemes, at the
   case's knot span (30 runs);
2. four runs kept whole for Fig. 5-8 (gamma 0.1 and 0.5, seed 0, both schemes);
3. unless ``quick``: the Fig. 9 sweep (gamma x T x draws x schemes, 770 runs for
   the case file's grid), with a progress bar;
4. ``results.json``, the PNG figures and ``report.md`` in the output folder.

The runs of steps 1 and 3 go through a pluggable ``runner`` (see
:func:`blockrc.paper.sweep.run_cells`); step 2 runs here with ``options``.
``blockrc paper`` passes the whole-run compiled path
(:data:`~blockrc.paper.runs.FAST_OPTIONS`) and a Dask runner; ``--reference``
the CVODES path (:data:`~blockrc.paper.runs.PAPER_OPTIONS`, the default here).
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Optional, Sequence

from . import figures
from .case import PaperCase
from .compare import PathComparison, compare_rows
from .report import write_report
from ..simulation import SimulationOptions
from .runs import PAPER_OPTIONS, run_case
from .sweep import Runner, aggregate_sweep, fig9_cells, run_cells, sequential_runner

#: Uncertainty levels and seeds of the table of cases.
CASE_GAMMAS = (0.0, 0.1, 0.5)
CASE_SEEDS = (0, 1, 2, 3, 4)
#: The runs drawn in Fig. 5-8: (small, large) uncertainty, and the seed.
FIGURE_GAMMAS = (0.1, 0.5)
FIGURE_SEED = 0
#: Default output folder.
DEFAULT_OUT = Path("results") / "paper"
#: Keys of a case entry in results.json, in the documented order (docs/paper.md).
CASE_KEYS = ("scheme", "gamma", "seed", "T", "max_error", "via_error", "via_error_per_cycle")
SWEEP_KEYS = ("scheme", "gamma", "T", "max_error", "via_error")


@dataclass
class PaperResults:
    """What :func:`reproduce` computed and wrote.

    Attributes
    ----------
    cases : list of dict
        The table of cases (``CASE_KEYS``).
    sweep : list of dict
        The Fig. 9 grid, max over draws (``SWEEP_KEYS``); empty when quick.
    files : dict of str to Path
        Everything written, by role (``results``, ``report``, ``fig5``, ...).
    timings_s : dict of str to float
        Wall time of each step [s].
    sweep_rows : list of dict
        Every run of the sweep (before the maximum over the draws); not in results.json.
    comparison : PathComparison, optional
        The cases and sweep cells against the ``reference`` runner, when one was given.
    """

    cases: list[dict[str, Any]]
    sweep: list[dict[str, Any]]
    files: dict[str, Path] = field(default_factory=dict)
    timings_s: dict[str, float] = field(default_factory=dict)
    sweep_rows: list[dict[str, Any]] = field(default_factory=list)
    comparison: Optional[PathComparison] = None

    def to_json(self) -> dict[str, Any]:
        """The content of results.json."""
        return {"cases": self.cases, "sweep": self.sweep}


def case_cells(case: PaperCase, gammas: Sequence[float] = CASE_GAMMAS, seeds: Sequence[int] = CASE_SEEDS) -> list[dict[str, Any]]:
    """The cells of the table of cases, at the case's knot span, RC first."""
    return [
        {"scheme": scheme, "gamma": float(g), "T": case.knot_span_s, "seed": int(s)}
        for scheme in ("rc", "pid") for g in gammas for s in seeds
    ]


def figure_traces(case: PaperCase, options: Optional[SimulationOptions] = None) -> dict[tuple[str, float], figures.Trace]:
    """The runs of Fig. 5-8, kept whole and sampled: ``(scheme, gamma) -> Trace``.

    ``options`` default to :data:`~blockrc.paper.runs.PAPER_OPTIONS`; the traces need only ``q``.
    """
    traces = {}
    for gamma in FIGURE_GAMMAS:
        for scheme in ("pid", "rc"):
            _, result = run_case(case, scheme, gamma, FIGURE_SEED, options=options, keep_result=True)
            assert result is not None  # keep_result=True
            traces[(scheme, gamma)] = figures.Trace.from_result(result, case, scheme, gamma, FIGURE_SEED)
    return traces


def reproduce(
    out: Path = DEFAULT_OUT,
    quick: bool = False,
    runner: Optional[Runner] = None,
    case: Optional[PaperCase] = None,
    progress: bool = True,
    gammas: Sequence[float] = CASE_GAMMAS,
    seeds: Sequence[int] = CASE_SEEDS,
    options: Optional[SimulationOptions] = None,
    reference: Optional[Runner] = None,
) -> PaperResults:
    """Reproduce the paper's results into ``out``.

    Parameters
    ----------
    out : Path
        Output folder (created).
    quick : bool
        Skip the Fig. 9 sweep (``"sweep": []`` in results.json, no Fig. 9).
    runner : callable, optional
        ``runner(cells) -> rows`` for the table of cases and the sweep; default
        :func:`~blockrc.paper.sweep.sequential_runner` with a progress bar.
    case : PaperCase, optional
        Default: the case file.
    progress : bool
        Progress bars of the default runner.
    gammas, seeds : sequence
        The table of cases (default: gamma 0, 0.1, 0.5 and seeds 0-4).
        The sweep's grid is the case's (``sweep_gamma``, ``sweep_T``, ``sweep_draws``).
    options : SimulationOptions, optional
        Simulation options of the figure runs and of the default runner;
        default :data:`~blockrc.paper.runs.PAPER_OPTIONS` (CVODES). A given
        ``runner`` brings its own.
    reference : callable, optional
        A second runner (e.g. the CVODES path): every case and sweep cell is run
        through it too, and :attr:`PaperResults.comparison` compares the two.

    Returns
    -------
    PaperResults
    """
    case = case if case is not None else PaperCase.from_file()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    timings: dict[str, float] = {}

    def run(cells: list[dict[str, Any]], desc: str) -> list[dict[str, Any]]:
        chosen = runner or (lambda c: sequential_runner(c, case, progress=progress, options=options, desc=desc))
        return run_cells(cells, chosen)

    started = time.perf_counter()
    rows = run(case_cells(case, gammas, seeds), "cases")
    cases = [{k: row[k] for k in CASE_KEYS} for row in rows]
    timings["cases"] = time.perf_counter() - started

    started = time.perf_counter()
    traces = figure_traces(case, options)
    timings["figure runs"] = time.perf_counter() - started

    sweep: list[dict[str, Any]] = []
    sweep_rows: list[dict[str, Any]] = []
    if not quick:
        started = time.perf_counter()
        sweep_rows = run(fig9_cells(case), "Fig. 9 sweep")
        sweep = [{k: row[k] for k in SWEEP_KEYS} for row in aggregate_sweep(sweep_rows)]
        timings["sweep"] = time.perf_counter() - started

    results = PaperResults(cases, sweep, timings_s=timings, sweep_rows=sweep_rows)
    if reference is not None:
        started = time.perf_counter()
        cells = case_cells(case, gammas, seeds) + (fig9_cells(case) if not quick else [])
        results.comparison = compare_rows(rows + sweep_rows, run_cells(cells, reference))
        timings["reference runs"] = time.perf_counter() - started
    started = time.perf_counter()
    results.files.update(_write_figures(out, case, traces, rows, sweep))
    results_path = out / "results.json"
    results_path.write_text(json.dumps(results.to_json(), indent=1) + "\n")
    results.files["results"] = results_path
    timings["figures"] = time.perf_counter() - started
    results.files["report"] = write_report(out / "report.md", results, case, quick, options or PAPER_OPTIONS)
    return results


def _write_figures(
    out: Path, case: PaperCase, traces: dict[tuple[str, float], figures.Trace],
    rows: list[dict[str, Any]], sweep: list[dict[str, Any]],
) -> dict[str, Path]:
    small, large = FIGURE_GAMMAS
    files = {
        "fig5": figures.plot_trajectories(traces[("pid", small)], traces[("rc", small)], out / "fig5_trajectories.png"),
        "fig6": figures.plot_errors(traces[("pid", small)], traces[("rc", small)], out / "fig6_errors_10pct.png"),
        "fig7": figures.plot_last_cycle_errors(traces[("rc", small)], traces[("rc", large)], out / "fig7_rc_last_cycle.png",
                                               case.cycles),
        "fig8": figures.plot_errors(traces[("pid", large)], traces[("rc", large)], out / "fig8_errors_50pct.png",
                                    figure="Fig. 8"),
        "convergence": figures.plot_convergence(rows, out / "rc_convergence.png", case.rc_on_cycle),
    }
    if sweep:
        files["fig9"] = figures.plot_sweep(sweep, out / "fig9_sweep.png")
    return files
