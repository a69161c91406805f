"""``blockrc paper``: reproduce the paper's results on the fast path, on Dask.

Runs the case file's runs (:func:`blockrc.paper.reproduce.reproduce`) and writes
into ``DIR`` (default ``results/paper/``): ``results.json``, the PNG figures
(Fig. 5-9 and the RC convergence) and ``report.md``. ``--quick`` skips the
Fig. 9 sweep.

By default every run is compiled whole to C (:data:`blockrc.paper.runs.FAST_OPTIONS`;
each of the 14 diagrams is traced and compiled once per machine and cached) and
the cases and the sweep run on a local Dask cluster of ``--workers`` processes
(or on ``--scheduler``). ``--reference`` runs the CVODES path instead
(:data:`~blockrc.paper.runs.PAPER_OPTIONS`); ``--compare`` runs every case and
sweep cell on both and checks that their metrics agree within 1e-6 rad (exit
code 1 if not). Prints the summary table, the checks and the wall times.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
import time
from pathlib import Path
from typing import Any, Iterator, Optional, Sequence

from .errors import CommandLineError
from .timing import format_steps, process_elapsed_s

HELP = "reproduce the paper (compiled runs on Dask): results.json, figures and report.md"
MODEL_OPTIONS = False
#: Cells per Dask task (one compiled call of the mapped run function each).
DEFAULT_BATCH_SIZE = 55


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the arguments of ``blockrc paper``."""
    from ..paper.reproduce import DEFAULT_OUT

    parser.add_argument("--out", type=Path, metavar="DIR", default=DEFAULT_OUT,
                        help="output folder (default: %(default)s)")
    parser.add_argument("--quick", action="store_true", help="skip the Fig. 9 sweep")
    path = parser.add_mutually_exclusive_group()
    path.add_argument("--reference", action="store_true",
                      help="run on the CVODES path (rtol 1e-10) instead of the whole run compiled to C")
    path.add_argument("--compare", action="store_true",
                      help="also run every case and sweep cell on the CVODES path and check that the metrics "
                      "agree within 1e-6 rad (exit code 1 if not)")
    parser.add_argument("--workers", type=int, default=2, metavar="N",
                        help="worker processes of the local Dask cluster (default 2; 0 runs in this process)")
    parser.add_argument("--scheduler", metavar="ADDR", help="use a running Dask scheduler, e.g. tcp://127.0.0.1:8786")
    parser.add_argument("--batch-size", type=int, default=DEFAULT_BATCH_SIZE, metavar="N",
                        help="cells per task, run as one batch (default %(default)s)")
    parser.add_argument(
        "--progress", action=argparse.BooleanOptionalAction, default=True,
        help="progress bars on stderr (default: on)",
    )


def run(args: argparse.Namespace, model_options: Sequence[str]) -> int:
    """Run ``blockrc paper``; returns the exit code (1 if the paths differ under ``--compare``)."""
    from ..paper.case import PaperCase
    from ..paper.report import acceptance_checks, summary_table
    from ..paper.reproduce import reproduce
    from ..paper.runs import FAST_OPTIONS, PAPER_OPTIONS
    from ..paper.dask_runner import dask_runner

    if args.workers < 0:
        raise CommandLineError("--workers must be 0 or more", option="--workers", found=args.workers)
    if args.batch_size < 1:
        raise CommandLineError("--batch-size must be at least 1", option="--batch-size", found=args.batch_size)
    imported = process_elapsed_s()
    case = PaperCase.from_file()
    options = PAPER_OPTIONS if args.reference else FAST_OPTIONS
    with _cluster(args.workers, args.scheduler) as (client, info):
        common: dict[str, Any] = dict(case=case, client=client, workers=0, batch_size=args.batch_size,
                                      progress=args.progress)
        runner = dask_runner(options=options, **common)
        reference = dask_runner(options=PAPER_OPTIONS, **common) if args.compare else None
        results = reproduce(args.out, quick=args.quick, runner=runner, case=case, progress=args.progress,
                            options=options, reference=reference)
        made = _cache_counts(client)
        stopping = time.perf_counter()
    stop_s = time.perf_counter() - stopping
    print(summary_table(results.cases))
    for what, ok, measured in acceptance_checks(results.cases, case):
        print(f"{'pass' if ok else 'FAIL'}  {what}: {measured}")
    if results.sweep:
        print(f"sweep     {len(results.sweep)} cells (max over draws), in results.json and fig9_sweep.png")
    if results.comparison is not None:
        print(f"compare   {results.comparison.format()}")
        (Path(args.out) / "comparison.json").write_text(_json(results.comparison.to_json()))
        print(f"wrote     {Path(args.out) / 'comparison.json'}")
    for path in results.files.values():
        print(f"wrote     {path}")
    where = "in this process" if info is None else f"{info.workers} Dask worker(s) at {info.address}"
    print(f"runs      {_path_text(options)}, {where}; {made}")
    steps = {"import": imported, **({"cluster start": info.start_s} if info is not None else {}),
             **results.timings_s, **({"cluster stop": stop_s} if info is not None else {})}
    total = process_elapsed_s()
    steps["other"] = max(0.0, total - sum(steps.values()))  # the case file, report.md, counting, printing
    print(f"wall time {total:.1f} s since the command started ({format_steps(steps)})")
    sys.stdout.flush()
    return 1 if results.comparison is not None and not results.comparison.agree else 0


@contextlib.contextmanager
def _cluster(workers: int, scheduler: Optional[str]) -> Iterator[tuple[Any, Any]]:
    """A Dask client and its cluster info, or ``(None, None)`` with ``--workers 0``."""
    if scheduler is None and workers == 0:
        yield None, None
        return
    from ..sweep.cluster import connect

    with connect(workers, scheduler, ("blockrc.paper.sweep_target",)) as (client, info):
        yield client, info


def _cache_counts(client: Any) -> str:
    """What the runs traced, compiled and loaded from the cache, over this process and the workers."""
    from ..simulation import cache

    totals = dict(cache.counters())
    if client is not None:
        for counts in client.run(cache.counters).values():
            for key, value in counts.items():
                totals[key] = totals.get(key, 0) + value
    return (f"{totals.get('trace', 0)} whole-run function(s) built, {totals.get('compile', 0)} C compilation(s), "
            f"{totals.get('hit', 0)} loaded from the cache")


def _path_text(options: Any) -> str:
    if options.whole_run:
        return f"whole run compiled to C (RK4, step {options.step_s:g} s)"
    return f"CVODES (rtol {options.rtol:g}, atol {options.atol:g})"


def _json(data: Any) -> str:
    import json

    return json.dumps(data, indent=1) + "\n"
