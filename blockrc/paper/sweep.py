"""The Fig. 9 sweep: cells, one run per cell, a pluggable runner, the maxima.

A *cell* is a plain dict ``{"scheme", "gamma", "T", "seed"}``: one run of one
scheme on the case with knot span ``T`` and the controller's model drawn for
``(gamma, seed)``. :func:`run_cell` runs it and returns a *row*: the cell plus
``max_error``, ``via_error`` and ``via_error_per_cycle`` (case-file
definitions, :mod:`.metrics`). :func:`run_cells` runs a list of cells through a
*runner*, any callable ``runner(cells) -> rows`` (same order), by default
:func:`sequential_runner` with a progress bar; a parallel runner (e.g. Dask)
plugs in there. :func:`aggregate_sweep` reduces the rows to the figure: the
maximum over the draws of each ``(scheme, gamma, T)``.
"""

from __future__ import annotations

import numbers
import sys
from typing import Any, Callable, Iterable, Optional, Sequence

from ..errors import ParameterError
from ..simulation import SimulationOptions
from .case import PaperCase
from .runs import run_case

#: The keys of a cell.
CELL_KEYS = ("scheme", "gamma", "T", "seed")
#: The schemes compared in Fig. 9: (a) integral, (b) repetitive.
SCHEMES = ("pid", "rc")

Cell = dict[str, Any]
Row = dict[str, Any]
Runner = Callable[[Sequence[Cell]], Iterable[Row]]


def fig9_cells(
    case: Optional[PaperCase] = None,
    gammas: Optional[Sequence[float]] = None,
    knot_spans: Optional[Sequence[float]] = None,
    draws: Optional[int] = None,
    schemes: Sequence[str] = SCHEMES,
) -> list[Cell]:
    """The cells of the Fig. 9 grid: schemes x gamma x T x draws.

    Parameters
    ----------
    case : PaperCase, optional
        Gives the defaults: ``sweep_gamma``, ``sweep_T`` and ``sweep_draws``
        (default: the case file).
    gammas : sequence of float, optional
        Uncertainty levels (``0.1`` is +-10 %).
    knot_spans : sequence of float, optional
        Knot spans ``T`` [s].
    draws : int, optional
        Random draws per ``(gamma, T)``: seeds ``0 .. draws - 1``.
    schemes : sequence of str
        ``"pid"`` and/or ``"rc"``.

    Returns
    -------
    list of dict
        ``{"scheme", "gamma", "T", "seed"}``, ordered by ``T`` first (the knot span
        changes the diagram; the other keys only its numbers), then scheme, gamma
        and seed.

    Examples
    --------
    >>> len(fig9_cells())
    770
    """
    case = case if case is not None else PaperCase.from_file()
    gammas = case.sweep_gamma if gammas is None else tuple(gammas)
    knot_spans = case.sweep_T if knot_spans is None else tuple(knot_spans)
    draws = case.sweep_draws if draws is None else draws
    if isinstance(draws, bool) or not isinstance(draws, int) or draws < 1:
        raise ParameterError("draws must be an integer >= 1", parameter="draws", found=repr(draws))
    if not gammas or not knot_spans:
        raise ParameterError(
            "the sweep needs at least one gamma and one knot span", parameter="gammas, knot_spans",
            found=f"{len(gammas)} gammas, {len(knot_spans)} knot spans",
        )
    for scheme in schemes:
        check_scheme(scheme)
    return [
        {"scheme": scheme, "gamma": float(gamma), "T": float(T), "seed": seed}
        for T in knot_spans
        for scheme in schemes
        for gamma in gammas
        for seed in range(draws)
    ]


def run_cell(cell: Cell, case: Optional[PaperCase] = None, options: Optional[SimulationOptions] = None) -> Row:
    """Run one cell and measure it.

    Parameters
    ----------
    cell : dict
        ``{"scheme", "gamma", "T", "seed"}`` (see :func:`fig9_cells`).
    case : PaperCase, optional
        The case whose knot span is replaced by ``cell["T"]``; default the case file.
    options : SimulationOptions, optional
        Default :data:`~blockrc.paper.runs.PAPER_OPTIONS`.

    Returns
    -------
    dict
        ``scheme, gamma, T, seed, max_error, via_error, via_error_per_cycle``
        (errors in rad, plain Python floats).
    """
    scheme, gamma, T, seed = _checked_cell(cell)
    base = case if case is not None else PaperCase.from_file()
    run, _ = run_case(base.with_knot_span(T), scheme, gamma, seed, options=options)
    m = run.metrics
    return {
        "scheme": scheme, "gamma": gamma, "T": T, "seed": seed,
        "max_error": float(m.max_error), "via_error": float(m.via_error),
        "via_error_per_cycle": [float(v) for v in m.via_error_per_cycle],
    }


def sequential_runner(
    cells: Sequence[Cell], case: Optional[PaperCase] = None, progress: bool = True,
    options: Optional[SimulationOptions] = None, desc: str = "Fig. 9 sweep",
) -> list[Row]:
    """Run the cells one after the other in this process, with a tqdm progress bar.

    Parameters
    ----------
    cells : sequence of dict
        The cells.
    case : PaperCase, optional
        Passed to :func:`run_cell` (read once here when omitted).
    progress : bool
        Show the progress bar (on stderr).
    options : SimulationOptions, optional
        Passed to :func:`run_cell`.
    desc : str
        Label of the progress bar.
    """
    from tqdm import tqdm

    base = case if case is not None else PaperCase.from_file()
    rows = []
    with tqdm(total=len(cells), desc=desc, unit="run", file=sys.stderr, disable=not progress) as bar:
        for cell in cells:
            rows.append(run_cell(cell, base, options))
            bar.set_postfix_str(f"{cell['scheme']} T={cell['T']:g} gamma={cell['gamma']:g}", refresh=False)
            bar.update()
    return rows


def run_cells(cells: Sequence[Cell], runner: Optional[Runner] = None, case: Optional[PaperCase] = None) -> list[Row]:
    """Run cells through ``runner`` (default :func:`sequential_runner`) and check the rows.

    Parameters
    ----------
    cells : sequence of dict
        The cells.
    runner : callable, optional
        ``runner(cells) -> iterable of rows``, one row per cell, in order, each as
        :func:`run_cell` returns it. Default: :func:`sequential_runner` on ``case``.
    case : PaperCase, optional
        The case of the default runner.

    Returns
    -------
    list of dict
        The rows.
    """
    cells = list(cells)
    rows = list(runner(cells)) if runner is not None else sequential_runner(cells, case)
    if len(rows) != len(cells):
        raise ParameterError(
            "the sweep runner returned the wrong number of rows", parameter="runner",
            expected=f"{len(cells)} rows, one per cell", found=f"{len(rows)} rows",
        )
    for cell, row in zip(cells, rows):
        if any(row.get(k) != cell[k] for k in CELL_KEYS):
            raise ParameterError(
                "the sweep runner returned a row for another cell (rows must come in the cells' order)",
                parameter="runner", expected={k: cell[k] for k in CELL_KEYS},
                found={k: row.get(k) for k in CELL_KEYS},
            )
    return rows


def aggregate_sweep(rows: Iterable[Row]) -> list[Row]:
    """The maximum over the draws of each ``(scheme, gamma, T)`` (Fig. 9).

    Returns
    -------
    list of dict
        ``{"scheme", "gamma", "T", "max_error", "via_error"}``, sorted by scheme,
        gamma, T; both errors are maxima over the draws of the cell.
    """
    cells: dict[tuple[str, float, float], Row] = {}
    for row in rows:
        key = (row["scheme"], float(row["gamma"]), float(row["T"]))
        best = cells.setdefault(key, {"scheme": key[0], "gamma": key[1], "T": key[2], "max_error": 0.0, "via_error": 0.0})
        best["max_error"] = max(best["max_error"], float(row["max_error"]))
        best["via_error"] = max(best["via_error"], float(row["via_error"]))
    return [cells[k] for k in sorted(cells)]


def check_scheme(scheme: Any) -> str:
    """``scheme`` if it is one of :data:`SCHEMES`, else a :class:`~blockrc.errors.ParameterError`."""
    if scheme not in SCHEMES:
        raise ParameterError("unknown scheme", parameter="scheme", expected="'pid' or 'rc'", found=repr(scheme))
    return scheme


def _checked_cell(cell: Cell) -> tuple[str, float, float, int]:
    missing = [k for k in CELL_KEYS if k not in cell]
    if missing:
        raise ParameterError(
            "a sweep cell is missing keys", parameter="cell", expected=", ".join(CELL_KEYS),
            found=", ".join(sorted(cell)) or "no keys",
        )
    seed = cell["seed"]
    integral = isinstance(seed, numbers.Integral) or (isinstance(seed, float) and seed.is_integer())
    if isinstance(seed, bool) or not integral:
        raise ParameterError("seed must be an integer", parameter="seed", found=repr(seed))
    return check_scheme(cell["scheme"]), float(cell["gamma"]), float(cell["T"]), int(seed)
