"""``blockrc paper [--out DIR] [--quick]``: reproduce the paper's results.

Runs the case file's runs (:func:`blockrc.paper.reproduce.reproduce`) and writes
into ``DIR`` (default ``results/paper/``): ``results.json``, the PNG figures
(Fig. 5-9 and the RC convergence) and ``report.md``. ``--quick`` skips the
Fig. 9 sweep (under a minute). Prints the summary table and the wall time.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Sequence

HELP = "reproduce the paper: run the case file's runs, write results.json, figures and report.md"
MODEL_OPTIONS = False


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the arguments of ``blockrc paper``."""
    from ..paper.reproduce import DEFAULT_OUT

    parser.add_argument("--out", type=Path, metavar="DIR", default=DEFAULT_OUT,
                        help="output folder (default: %(default)s)")
    parser.add_argument("--quick", action="store_true", help="skip the Fig. 9 sweep (finishes in under a minute)")
    parser.add_argument(
        "--progress", action=argparse.BooleanOptionalAction, default=True,
        help="progress bars on stderr (default: on)",
    )


def run(args: argparse.Namespace, model_options: Sequence[str]) -> int:
    """Run ``blockrc paper``; returns the exit code."""
    from ..paper.case import PaperCase
    from ..paper.report import acceptance_checks, summary_table
    from ..paper.reproduce import reproduce

    case = PaperCase.from_file()
    started = time.perf_counter()
    results = reproduce(args.out, quick=args.quick, case=case, progress=args.progress)
    wall = time.perf_counter() - started
    print(summary_table(results.cases))
    for what, ok, measured in acceptance_checks(results.cases, case):
        print(f"{'pass' if ok else 'FAIL'}  {what}: {measured}")
    if results.sweep:
        print(f"sweep     {len(results.sweep)} cells (max over draws), in results.json and fig9_sweep.png")
    for path in results.files.values():
        print(f"wrote     {path}")
    steps = ", ".join(f"{k} {v:.1f} s" for k, v in results.timings_s.items())
    print(f"wall time {wall:.1f} s ({steps})")
    sys.stdout.flush()
    return 0
