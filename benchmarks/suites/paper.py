"""The main table: the case file's RC run timed for every implementation, back to back.

Every row first runs once untimed (its result gives ``max_error``: the largest
``|q - q_ref|`` over both joints on 8 points per knot span, 721 instants, against
the tight reference), then ``repeats`` timed runs; ``median_s`` is their median and
``ratio_to_floor`` divides it by the compiled floor's median.  A row whose first
run takes long gets fewer timed runs (never fewer than 3), and says so.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Optional

import numpy as np
from tqdm import tqdm

from ..machine import describe, format_machine, load_average
from ..paper_rc import RcRun, comparison_grid, paper_rc_run
from ..rows import Prepared
from ..timing import repeat, time_call

HELP = "the paper's RC run (45 s) in blockrc, bdsim, PathSim, scipy and a compiled C floor"

#: The accuracy every row must reach [rad].
ACCURACY_RAD = 1e-8
#: Reference tolerances (scipy DOP853).
REFERENCE_RTOL, REFERENCE_ATOL = 1e-12, 1e-14
#: A row's timed runs together should stay under this [s]; slow rows get fewer runs (>= 3).
TIME_BUDGET_S = 40.0
MIN_SLOW_REPEATS = 3
FLOOR = "floor"
#: blockrc options of the second blockrc row: the loosest that meet 1e-8 on this case
#: (at the default rtol 1e-8 / atol 1e-10 blockrc's CVODES-BDF error is ~2e-7).
BLOCKRC_TIGHT = {"rtol": 1e-9, "atol": 1e-11}
#: blockrc's whole-run compiled path: RK4 at a fixed step, generated C (compiled once, cached), recording q
#: (what every row computes).
BLOCKRC_UNROLLED = {"whole_run": True, "step_s": 4e-3, "jit": True, "record": ("q",)}


@dataclass
class RowSpec:
    """A row: its key (for --rows), its label and how to prepare it."""

    key: str
    label: str
    prepare: Callable[[RcRun, np.ndarray], Prepared]


@dataclass
class RowResult:
    key: str
    name: str
    times_s: tuple[float, ...]
    max_error: float
    notes: list[str] = field(default_factory=list)
    setup_s: float = 0.0
    first_s: float = 0.0
    cpu_times_s: tuple[float, ...] = ()

    @property
    def median_s(self) -> float:
        return float(np.median(self.times_s))

    @property
    def cpu_median_s(self) -> float:
        return float(np.median(self.cpu_times_s)) if self.cpu_times_s else float("nan")


def _floor(run: RcRun, grid: np.ndarray) -> Prepared:
    from ..rows import casadi_floor

    return casadi_floor.prepare(run, grid)


def _blockrc(run: RcRun, grid: np.ndarray) -> Prepared:
    from ..rows import blockrc_row

    return blockrc_row.prepare(run, grid)


def _blockrc_tight(run: RcRun, grid: np.ndarray) -> Prepared:
    from blockrc.simulation import SimulationOptions

    from ..rows import blockrc_row

    return blockrc_row.prepare(run, grid, SimulationOptions(**BLOCKRC_TIGHT))


def _blockrc_unrolled(run: RcRun, grid: np.ndarray) -> Prepared:
    from blockrc.simulation import SimulationOptions

    from ..rows import blockrc_row

    return blockrc_row.prepare(run, grid, SimulationOptions(**BLOCKRC_UNROLLED))


def _blockrc_first(run: RcRun, grid: np.ndarray) -> Prepared:
    from ..rows import blockrc_row

    from blockrc.simulation import SimulationOptions

    prepared = blockrc_row.prepare_build_and_first(run, grid, SimulationOptions(**BLOCKRC_TIGHT))
    return prepared


def _scipy(run: RcRun, grid: np.ndarray) -> Prepared:
    from ..rows import scipy_row

    return scipy_row.prepare(run, grid)


def _bdsim(run: RcRun, grid: np.ndarray) -> Prepared:
    from ..rows import bdsim_row

    return bdsim_row.prepare(run, grid)


def _pathsim(run: RcRun, grid: np.ndarray) -> Prepared:
    from ..rows import pathsim_row

    return pathsim_row.prepare(run, grid)


ROWS: tuple[RowSpec, ...] = (
    RowSpec(FLOOR, "CasADi RK4 -> C -O3 (floor)", _floor),
    RowSpec("blockrc", "blockrc whole run compiled (rk4, 4 ms, C, q)", _blockrc_unrolled),
    RowSpec("blockrc-cvodes", "blockrc CVODES (rtol 1e-9, atol 1e-11)", _blockrc_tight),
    RowSpec("blockrc-first", "blockrc build + first simulate (CVODES 1e-9)", _blockrc_first),
    RowSpec("scipy", "scipy solve_ivp DOP853 (one RHS)", _scipy),
    RowSpec("bdsim", "bdsim RK45", _bdsim),
    RowSpec("pathsim", "PathSim RKDP54", _pathsim),
)
#: Rows run only when asked for with --rows: blockrc at its default tolerances (rtol 1e-8) is
#: about 2e-7 rad off on this case, above the benchmark's 1e-8 accuracy bar.
EXTRA_ROWS: tuple[RowSpec, ...] = (
    RowSpec("blockrc-default", "blockrc CVODES (default options)", _blockrc),
)


def reference(run: RcRun, grid: np.ndarray) -> tuple[np.ndarray, dict[str, Any]]:
    """q on the grid from scipy DOP853 at rtol 1e-12, cross-checked against blockrc at rtol 1e-12."""
    from blockrc import simulate
    from blockrc.simulation import SimulationOptions

    from ..rows import blockrc_row, scipy_row

    dt, q_ref = time_call(lambda: scipy_row.solve(run, grid, "DOP853", REFERENCE_RTOL, REFERENCE_ATOL))
    result = simulate(blockrc_row.build_diagram(), run.stop_time_s,
                      options=SimulationOptions(rtol=REFERENCE_RTOL, atol=REFERENCE_ATOL))
    cross = float(np.max(np.abs(np.asarray(result.sample("q", grid)) - q_ref)))
    info = {
        "method": f"scipy solve_ivp DOP853, rtol={REFERENCE_RTOL:g}, atol={REFERENCE_ATOL:g}, one solve per knot span",
        "grid": f"{grid.size} instants, T/{(grid.size - 1) // run.spans} apart, 0 .. {run.stop_time_s:g} s",
        "wall_s": dt,
        "blockrc_rtol_1e-12_vs_reference": cross,
    }
    return q_ref, info


def run_rows(specs: list[RowSpec], repeats: int, progress: bool = True) -> tuple[list[RowResult], dict[str, Any]]:
    """Prepare and time every row back to back in this process."""
    run = paper_rc_run()
    grid = comparison_grid(run)
    q_ref, ref_info = reference(run, grid)
    results: list[RowResult] = []
    bar = tqdm(specs, desc="paper RC run", unit="row", disable=not progress, leave=False)
    for spec in bar:
        bar.set_postfix_str(spec.key)
        start = time.perf_counter()
        try:
            prepared = spec.prepare(run, grid)
        except ImportError as exc:  # a peer of the bench extra is missing: say so, keep going
            print(f"skipped row {spec.key}: {exc} (pip install -e \".[bench]\")")
            continue
        setup = time.perf_counter() - start
        first_s, first = time_call(prepared.simulate)
        error = float(np.max(np.abs(prepared.q_on_grid(first) - q_ref)))
        n = repeats
        notes = list(prepared.notes)
        if prepared.max_repeats is not None and prepared.max_repeats < n:
            n = prepared.max_repeats
        elif first_s * repeats > TIME_BUDGET_S:
            n = max(MIN_SLOW_REPEATS, min(repeats, int(TIME_BUDGET_S / max(first_s, 1e-9))))
        if n < repeats:
            notes.append(f"median of {n} timed runs (not {repeats}): one run takes {first_s:.2g} s")
        timing = repeat(prepared.simulate, n)
        results.append(RowResult(spec.key, spec.label, timing.times_s, error, notes, setup, first_s, timing.cpu_times_s))
    return results, ref_info


def to_json(results: list[RowResult], ref_info: dict[str, Any], repeats: int,
            load_before: Optional[list[float]] = None) -> dict[str, Any]:
    """The JSON document: ``{"rows": [{"name", "median_s", "max_error", "ratio_to_floor", ...}], ...}``."""
    floor = next((r for r in results if r.key == FLOOR), None)
    rows = []
    for r in results:
        rows.append({
            "name": r.name,
            "median_s": r.median_s,
            "max_error": r.max_error,
            "ratio_to_floor": (r.median_s / floor.median_s) if floor else None,
            "key": r.key,
            "accurate": bool(r.max_error <= ACCURACY_RAD),
            "runs": len(r.times_s),
            "times_s": list(r.times_s),
            "min_s": min(r.times_s),
            "cpu_median_s": r.cpu_median_s,
            "cpu_times_s": list(r.cpu_times_s),
            "setup_s": r.setup_s,
            "notes": r.notes,
        })
    return {
        "rows": rows,
        "accuracy_rad": ACCURACY_RAD,
        "all_accurate": all(row["accurate"] for row in rows),
        "reference": ref_info,
        "targets": targets(results),
        "repeats": repeats,
        "machine": describe(load_before if load_before is not None else load_average()),
        "created": time.strftime("%Y-%m-%d %H:%M:%S"),
    }


def targets(results: list[RowResult]) -> dict[str, Any]:
    """The speed targets (vs the floor and the peers), evaluated on this run (None when a row is missing)."""
    by = {r.key: r for r in results}
    out: dict[str, Any] = {}
    if "blockrc" in by and FLOOR in by:
        ratio = by["blockrc"].median_s / by[FLOOR].median_s
        out["blockrc <= 2x floor"] = {"ratio": ratio, "met": ratio <= 2.0}
        cpu_ratio = by["blockrc"].cpu_median_s / by[FLOOR].cpu_median_s
        out["blockrc <= 2x floor (CPU time)"] = {"ratio": cpu_ratio, "met": bool(cpu_ratio <= 2.0)}
        best = min(by["blockrc"].times_s) / min(by[FLOOR].times_s)
        out["blockrc <= 2x floor (fastest runs)"] = {"ratio": best, "met": best <= 2.0}
    for peer in ("bdsim", "pathsim"):
        if "blockrc" in by and peer in by:
            speedup = by[peer].median_s / by["blockrc"].median_s
            out[f"blockrc >= 200x faster than {peer}"] = {"speedup": speedup, "met": speedup >= 200.0}
    return out


def format_table(doc: dict[str, Any]) -> str:
    """The table as text (also used in docs/benchmarks.md)."""
    lines = [f"{'row':44s} {'median [s]':>11s} {'x floor':>9s} {'CPU [s]':>10s} {'max_error':>10s} {'runs':>5s}  check"]
    for row in doc["rows"]:
        ratio = row["ratio_to_floor"]
        check = "ok" if row["accurate"] else f"FAIL > {doc['accuracy_rad']:g}"
        lines.append(f"{row['name']:44s} {row['median_s']:11.4g} {ratio if ratio is not None else float('nan'):9.1f} "
                     f"{row.get('cpu_median_s', float('nan')):10.4g} {row['max_error']:10.2e} {row['runs']:5d}  {check}")
    return "\n".join(lines)


def format_report(doc: dict[str, Any]) -> str:
    """Table, notes, reference and targets."""
    out = [format_table(doc), "", format_machine(doc["machine"])]
    ref = doc["reference"]
    out.append(f"reference: {ref['method']}; {ref['grid']}; blockrc at rtol 1e-12 differs from it by "
               f"{ref['blockrc_rtol_1e-12_vs_reference']:.2e} rad")
    for row in doc["rows"]:
        for note in row["notes"]:
            out.append(f"  [{row['key']}] {note}")
    for name, t in doc["targets"].items():
        value = t.get("ratio", t.get("speedup"))
        out.append(f"target {name}: {value:.3g} -> {'met' if t['met'] else 'NOT met'}")
    failing = [row["name"] for row in doc["rows"] if not row["accurate"]]
    if failing:
        out.append(f"ACCURACY CHECK FAILED (max_error > {doc['accuracy_rad']:g} rad): " + ", ".join(failing))
    else:
        out.append(f"accuracy check passed: every row's max_error <= {doc['accuracy_rad']:g} rad")
    return "\n".join(out)


def add_arguments(parser: Any) -> None:
    parser.add_argument("--repeats", type=int, default=5, help="timed runs per row (median reported; default 5)")
    parser.add_argument("--rows", default=None, metavar="A,B",
                        help="rows to run: " + ", ".join(s.key for s in ROWS + EXTRA_ROWS)
                        + " (default: all but " + ", ".join(s.key for s in EXTRA_ROWS) + ")")
    parser.add_argument("--json", type=Path, default=None, metavar="FILE",
                        help="write the JSON here (default benchmarks/results/latest.json)")


def select_rows(keys: Optional[str]) -> list[RowSpec]:
    if not keys:
        return list(ROWS)
    wanted = [k.strip() for k in keys.split(",") if k.strip()]
    known = {s.key: s for s in ROWS + EXTRA_ROWS}
    unknown = [k for k in wanted if k not in known]
    if unknown:
        from blockrc.errors import ParameterError

        raise ParameterError("unknown benchmark row", parameter="--rows", expected=", ".join(known),
                             found=", ".join(unknown))
    return [known[k] for k in wanted]


def run(args: Any) -> dict[str, Any]:
    """Run the table, print it, write the JSON; returns the document."""
    specs = select_rows(args.rows)
    load_before = load_average()
    results, ref_info = run_rows(specs, args.repeats, progress=not args.no_progress)
    doc = to_json(results, ref_info, args.repeats, load_before)
    path = args.json or (args.results_dir / "latest.json")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(doc, indent=2) + "\n")
    print(format_report(doc))
    print(f"wrote {path}")
    return doc
