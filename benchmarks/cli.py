"""Command line of the benchmarks: ``python -m benchmarks [SUITE ...] [options]``.

Suites (sub-benchmarks, by name): ``paper`` (default: the main table), ``build``,
``chain``, ``profile``; ``all`` runs every one.  ``--profile`` adds ``profile``
to whatever else runs.  Results go to ``benchmarks/results/`` (``latest.json``,
``build.json``, ``chain.json``, ``chain.png``, ``profile.json``).
Exit code 0; 1 when a row of the paper table misses the 1e-8 accuracy check; 2 for bad arguments.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from pathlib import Path
from typing import Optional, Sequence

from blockrc.errors import BlockrcError, ParameterError

from .suites import SUITES

RESULTS_DIR = Path(__file__).resolve().parent / "results"


def build_parser(prog: str = "python -m benchmarks") -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog=prog, description="blockrc benchmarks: speed against peers and scaling.")
    add_arguments(parser)
    return parser


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare every option (shared by ``python -m benchmarks`` and ``blockrc bench``)."""
    helps = {name: importlib.import_module(f".suites.{name}", __package__).HELP for name in SUITES}
    parser.add_argument("suites", nargs="*", metavar="SUITE",
                        help="sub-benchmarks to run (default: paper); 'all' for every one: "
                        + "; ".join(f"{k}: {v}" for k, v in helps.items()))
    parser.add_argument("--profile", action="store_true", help="also print the cProfile top 15 of blockrc's run")
    parser.add_argument("--results-dir", type=Path, default=RESULTS_DIR, metavar="DIR",
                        help="where results are written (default benchmarks/results/)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")
    for name in SUITES:
        importlib.import_module(f".suites.{name}", __package__).add_arguments(parser)


def selected_suites(args: argparse.Namespace) -> list[str]:
    names = list(args.suites) or ["paper"]
    if "all" in names:
        names = list(SUITES)
    unknown = [n for n in names if n not in SUITES]
    if unknown:
        raise ParameterError("unknown benchmark suite", parameter="SUITE", expected=", ".join(SUITES) + ", all",
                             found=", ".join(unknown))
    if args.profile and "profile" not in names:
        names.append("profile")
    return names


def run(args: argparse.Namespace) -> int:
    """Run the selected suites in order; 1 if the paper table's accuracy check failed."""
    code = 0
    for i, name in enumerate(selected_suites(args)):
        if i:
            print()
        print(f"=== {name}")
        doc = importlib.import_module(f".suites.{name}", __package__).run(args)
        if name == "paper" and not doc.get("all_accurate", True):
            code = 1
    return code


def main(argv: Optional[Sequence[str]] = None) -> int:
    """``python -m benchmarks``: exit 0, 1 (accuracy check failed) or 2 (bad arguments)."""
    try:
        return run(build_parser().parse_args(argv))
    except BlockrcError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
