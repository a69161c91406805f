"""``blockrc sweep``: run a grid or sample of parameters on Dask, results in a resumable store.

Either the paper's Fig. 9 sweep (``--paper-fig9``: schemes x gamma x T x draws)
or a model file with swept parameters (``MODEL.py --param name=v1,v2 ...``). See
``docs/sweep.md``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any, Optional, Sequence

from ..errors import ParameterError
from ..paper.sweep import fig9_cells
from ..paper.sweep_target import PaperTarget
from ..sweep import ModelFileTarget, ParameterGrid, ParameterSample, ResultStore, export_table, run_sweep
from ..sweep.runner import DEFAULT_BATCH_SIZE
from ..sweep.space import UniformRange, parse_axis
from .errors import CommandInterrupted, CommandLineError, os_error_reason
from ..model_file import load_model, parse_model_options

HELP = "run a parameter sweep (the paper's Fig. 9, or a model file) on Dask, resumable"
MODEL_OPTIONS = True
#: Cells per task of ``--paper-fig9 --fast``: all cells of one diagram (11 gammas x 5 draws) in one compiled call.
FAST_BATCH_SIZE = 55


def _number_list(text: str) -> list[float]:
    try:
        return [float(v) for v in text.split(",") if v.strip()]
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}") from exc


def _name_list(text: str) -> list[str]:
    return [v.strip() for v in text.split(",") if v.strip()]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the arguments of ``blockrc sweep``."""
    parser.add_argument("model", nargs="?", type=Path, help="model file (defines build()); or use --paper-fig9")
    what = parser.add_argument_group("the paper's Fig. 9 sweep")
    what.add_argument("--paper-fig9", action="store_true",
                      help="sweep the paper's case: schemes x gamma x T x draws (case file grid: 770 runs)")
    what.add_argument("--gammas", type=_number_list, metavar="G,..", help="uncertainty levels (default: case file)")
    what.add_argument("--spans", type=_number_list, metavar="T,..", help="knot spans T [s] (default: case file)")
    what.add_argument("--draws", type=int, metavar="N", help="random draws per (gamma, T) (default: case file, 5)")
    what.add_argument("--schemes", type=_name_list, metavar="S,..", default=["pid", "rc"],
                      help="schemes, pid and/or rc (default: both)")
    what.add_argument("--cycles", type=int, metavar="N", help="cycles per run (default: case file, 10)")
    what.add_argument(
        "--fast", action="store_true",
        help="paper cells: compile each run whole to C (RK4, 4 ms step; blockrc.paper.runs.FAST_OPTIONS)",
    )
    model = parser.add_argument_group("a model file")
    model.add_argument("--param", action="append", default=[], metavar="NAME=V1,V2|NAME=LOW:HIGH",
                       help="a swept parameter: a build() option, or 'block/path.param' (set on the context); "
                       "repeat for more (a grid of all combinations)")
    model.add_argument("--sample", type=int, metavar="N", help="N random cells instead of the full grid")
    model.add_argument("--sample-seed", type=int, default=0, metavar="S", help="seed of --sample (default 0)")
    model.add_argument("--metric", action="append", default=[], metavar="KIND:SIGNAL",
                       help="final:SIGNAL or max_abs:SIGNAL; repeat for more (default: final values of SIGNALS)")
    model.add_argument("--stop-time", type=float, metavar="S", help="end time [s] (default: the model's STOP_TIME)")
    run = parser.add_argument_group("running")
    run.add_argument("--store", type=Path, metavar="FILE.sqlite",
                     help="results store (default: results/sweep/fig9.sqlite or results/sweep/<model>.sqlite)")
    run.add_argument("--resume", action="store_true", help="continue the sweep in --store, skipping finished cells")
    run.add_argument("--workers", type=int, default=2, metavar="N",
                     help="worker processes of the local Dask cluster (default 2; 0 runs in this process)")
    run.add_argument("--scheduler", metavar="ADDR", help="use a running Dask scheduler, e.g. tcp://127.0.0.1:8786")
    run.add_argument("--batch-size", type=int, default=None, metavar="N",
                     help=f"cells per task, run as one batch (default {DEFAULT_BATCH_SIZE}; "
                     f"{FAST_BATCH_SIZE} with --fast, whose runs take milliseconds)")
    run.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                     help="progress bar with ETA on stderr (default: when stderr is a terminal)")
    out = parser.add_argument_group("the table")
    out.add_argument("--export", type=Path, action="append", default=[], metavar="FILE.csv|FILE.json",
                     help="write the results table (repeatable)")
    out.add_argument("--max-over", type=_name_list, metavar="NAME,..",
                     help="aggregate the exported table by the max over these parameters "
                     "(default with --paper-fig9: seed; 'none' for every run)")
    parser.epilog = "Further --name value arguments after MODEL are fixed options of its build(); see docs/sweep.md."


def run(args: argparse.Namespace, model_options: Sequence[str]) -> int:
    """Run ``blockrc sweep``; returns the exit code."""
    target, cells, default_store = _target_and_cells(args, model_options)
    store = args.store or Path("results") / "sweep" / default_store
    progress = args.progress if args.progress is not None else sys.stderr.isatty()
    if args.workers < 0:
        raise CommandLineError("--workers must be 0 or more", option="--workers", found=args.workers)
    batch_size = args.batch_size if args.batch_size is not None else (
        FAST_BATCH_SIZE if args.paper_fig9 and args.fast else DEFAULT_BATCH_SIZE)
    try:
        summary = run_sweep(
            target, cells, store, workers=args.workers, scheduler=args.scheduler, resume=args.resume,
            batch_size=batch_size, progress=progress,
        )
    except KeyboardInterrupt:
        raise CommandInterrupted(f"the cells finished so far are in {store}; "
                                 "run the same command with --resume to continue") from None
    print(summary.format())
    over = _aggregate_over(args)
    if args.export:
        with ResultStore(store) as db:
            for path in args.export:
                try:
                    written = export_table(db, path, over=over)
                except OSError as exc:
                    raise CommandLineError(
                        "cannot write the exported table", option="--export", found=str(path),
                        reason=os_error_reason(exc),
                        hint=f"the sweep's {summary.done} results are safe in the store {store}; "
                        "run the same command with --resume and another --export FILE to write the table "
                        "(finished cells are not run again)",
                    ) from exc
                print(f"{'wrote':<14}{written}" + (f" (max over {', '.join(over)})" if over else ""))
    return 0 if summary.failed == 0 else 1


def _aggregate_over(args: argparse.Namespace) -> list[str]:
    if args.max_over is None:
        return ["seed"] if args.paper_fig9 else []
    return [] if args.max_over == ["none"] else list(args.max_over)


def _target_and_cells(args: argparse.Namespace, model_options: Sequence[str]) -> tuple[Any, Any, str]:
    if args.paper_fig9:
        if args.model is not None or args.param or args.sample or args.metric or model_options:
            raise CommandLineError(
                "--paper-fig9 takes no model file, --param, --sample or --metric",
                hint="give either --paper-fig9 or MODEL.py --param NAME=V1,V2",
            )
        from ..paper.runs import FAST_OPTIONS

        options = FAST_OPTIONS if args.fast else None
        paper = PaperTarget(options=options)
        if args.cycles is not None:
            if args.cycles < 1:
                raise CommandLineError("--cycles must be at least 1", option="--cycles", found=args.cycles)
            paper = PaperTarget(paper.case.with_(cycles=int(args.cycles)), options)
        return paper, fig9_cells(paper.case, args.gammas, args.spans, args.draws, args.schemes), "fig9.sqlite"
    if args.model is None:
        raise CommandLineError("give a model file or --paper-fig9", hint="blockrc sweep MODEL.py --param k=1,2,3")
    paper_only = [o for o, v in (("--gammas", args.gammas), ("--spans", args.spans), ("--draws", args.draws),
                                 ("--cycles", args.cycles)) if v is not None]
    if paper_only:
        raise CommandLineError("option only for --paper-fig9", option=paper_only[0])
    model = load_model(args.model)
    fixed = parse_model_options(list(model_options), model)
    axes: dict[str, Any] = {}
    for text in args.param:
        name, values = parse_axis(text)
        if name in axes:
            raise CommandLineError("parameter swept twice", option="--param", found=name)
        if name in fixed:
            raise CommandLineError("parameter both swept and fixed", option="--param", found=name)
        axes[name] = values
    if not axes:
        raise CommandLineError("nothing to sweep", hint="add --param NAME=V1,V2 (a build option or block/path.param)")
    target = ModelFileTarget(args.model, args.metric or None, args.stop_time, fixed)
    if args.sample is not None:
        cells: Any = ParameterSample(axes, args.sample, args.sample_seed)
    else:
        ranges = [n for n, v in axes.items() if isinstance(v, UniformRange)]
        if ranges:
            raise ParameterError("a range LOW:HIGH needs --sample N", parameter=ranges[0],
                                 hint="list the values (NAME=V1,V2) for a grid")
        cells = ParameterGrid(axes)
    return target, cells, f"{model.stem}.sqlite"


__all__ = ["HELP", "MODEL_OPTIONS", "add_arguments", "run"]
