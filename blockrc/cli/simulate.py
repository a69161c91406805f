"""``blockrc simulate MODEL.py``: run a model file, summarise, write CSV and a plot.

Writes ``results.csv`` (time, then the recorded signals: by default the exported
outputs, then every block output ``path.port``) and ``plot.png`` (the selected
signals) into ``--out`` (default ``results/<model stem>/``), and prints a
summary: blocks, sample times, engine, the time of each step (import, build,
compile, run, writing) adding up to the command's wall time, and the final
values of the selected signals (``--signals``, else the model's ``SIGNALS``,
else its exported outputs, else the first block outputs).

Progress: a bar on stderr when it is a terminal; otherwise (a log, a pipe) a
plain line every :data:`PROGRESS_LINE_EVERY_S` seconds of a long run. Before
writing a CSV larger than :data:`LARGE_CSV_BYTES` it prints a warning with the
estimated size.

The output folder is created before the run, so a bad ``--out`` is reported at
once. A run interrupted with Ctrl-C writes the results it kept (the interrupt's
``partial_result``) to ``results.partial.csv`` in the same folder.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections import Counter
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import Any, Optional, Sequence

import numpy as np

from ..drawing import sample_time_label, timing_label
from ..errors import DiagramError
from ..framework.diagram import Diagram
from ..framework.flat import FlatSystem
from ..simulation import SimulationOptions, SimulationResult, Simulator
from ..simulation.recording import default_record
from .errors import CommandInterrupted, CommandLineError, os_error_reason, os_error_text
from ..model_file import ModelFile, load_model, parse_model_options
from .timing import format_steps, process_elapsed_s

HELP = "simulate a model file; print a summary, write results.csv and plot.png"
MODEL_OPTIONS = True

#: Stop time [s] when neither --stop-time nor the model's STOP_TIME is given.
DEFAULT_STOP_TIME = 10.0
#: Signals shown when nothing is selected and the diagram exports no output.
MAX_DEFAULT_SIGNALS = 8
#: Number of steps of the progress bar.
PROGRESS_STEPS = 100
#: Without a terminal: a progress line at most this often [s] (none for shorter runs).
PROGRESS_LINE_EVERY_S = 10.0
#: A CSV estimated larger than this gets a warning before it is written [bytes].
LARGE_CSV_BYTES = 100_000_000
#: results.csv keeps every recorded sample up to this many rows; a longer run is
#: written on a uniform grid of about this many rows (``--output-interval-s``).
CSV_ROWS_BY_DEFAULT = 20_000
#: File name of the results kept by an interrupted run.
PARTIAL_CSV = "results.partial.csv"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the arguments of ``blockrc simulate``."""
    parser.add_argument("model", type=Path, help="model file (Python, defines build() returning a Diagram)")
    parser.add_argument(
        "--stop-time", type=float, metavar="S",
        help=f"end time [s] (default: the model's STOP_TIME, else {DEFAULT_STOP_TIME:g})",
    )
    parser.add_argument("--out", type=Path, metavar="DIR", help="output folder (default: results/<model stem>/)")
    parser.add_argument(
        "--engine", choices=("auto", "compiled", "interpreted"), default=None,
        help="simulation engine: compiled (CasADi + CVODES), interpreted (scipy), or auto (default)",
    )
    parser.add_argument("--path", choices=("auto", "compiled", "interpreted"), default=None, dest="old_path",
                        help=argparse.SUPPRESS)  # the deprecated name of --engine
    parser.add_argument("--rtol", type=float, metavar="R", help="relative tolerance (default %(default)s)",
                        default=SimulationOptions.rtol)
    parser.add_argument("--atol", type=float, metavar="A", help="absolute tolerance (default %(default)s)",
                        default=SimulationOptions.atol)
    parser.add_argument(
        "--method", metavar="NAME",
        help="integrator: bdf or adams (CVODES, the default bdf), rk4 (the same as --whole-run), or a solve_ivp "
        "method on the interpreted engine",
    )
    parser.add_argument("--whole-run", action="store_true",
                        help="compile the whole run into one function (fixed RK4 steps of at most --step-s)")
    parser.add_argument("--step-s", type=float, metavar="S", help="largest step of --whole-run [s]")
    parser.add_argument("--jit", action="store_true", help="generate C and compile it with gcc (compiled path)")
    parser.add_argument(
        "--record", metavar="all|signals|A,B", default=None,
        help="signals kept (and written to results.csv): all, signals (the exported outputs and the selected "
        "signals) or a list (default: all, with --whole-run: signals)",
    )
    parser.add_argument(
        "--signals", metavar="A,B", type=_comma_list,
        help="signals to print and plot: exported outputs or 'path.port' (default: the model's SIGNALS, "
        "else the exported outputs)",
    )
    parser.add_argument(
        "--output-interval-s", type=float, metavar="DT", default=None,
        help="rows of results.csv every DT seconds (default: every recorded sample, or a grid of about "
        f"{CSV_ROWS_BY_DEFAULT} rows on multiples of the fastest sample period when there are more; 0: every sample)",
    )
    parser.add_argument(
        "--progress", action=argparse.BooleanOptionalAction, default=None,
        help="show progress on stderr: a bar on a terminal, else a line every "
        f"{PROGRESS_LINE_EVERY_S:g} s (default: on, for runs that take over a second)",
    )
    parser.epilog = (
        "Further --name value arguments after MODEL are passed to the model's build(name=value); "
        "see docs/cli.md."
    )


@dataclass(frozen=True)
class Run:
    """What one ``blockrc simulate`` did (input to :func:`summary`).

    ``steps_s`` holds the wall time of each step [s]: ``import`` (from the
    start of the process: Python, blockrc and the command line), ``build``
    (loading the model file and building the diagram), ``compile`` (the
    simulator: per-block and fused functions, the CVODES integrator or the
    whole-run function, generated C), ``run`` and ``writing`` (CSV and plot).
    ``total_s`` is the time since the process started, when the summary is made.
    """

    model: ModelFile
    build_options: dict[str, Any]
    diagram: Diagram
    options: SimulationOptions
    result: SimulationResult
    signals: tuple[str, ...]
    stop_time: float
    steps_s: dict[str, float]
    total_s: float


def run(args: argparse.Namespace, model_options: Sequence[str]) -> int:
    """Run ``blockrc simulate``; returns the exit code."""
    steps = {"import": process_elapsed_s()}
    clock = time.perf_counter()
    model = load_model(args.model)
    build_options = parse_model_options(model_options, model)
    diagram = model.build(build_options)
    stop_time = _stop_time(args.stop_time, model)
    signals = _selected_signals(args.signals, model, diagram)
    options = _options(args, diagram, signals)
    show_progress = (args.progress if args.progress is not None else True) and not options.whole_run

    _check_output_interval(args.output_interval_s)  # refused before the run, not after it
    out = _output_folder(args.out if args.out is not None else Path("results") / model.stem)
    clock = _lap(steps, "build", clock)

    simulator = Simulator(diagram, options=options)
    if options.whole_run:  # the whole run is traced and compiled (or loaded) before it runs
        from ..simulation.unrolled import raise_if_not_unrollable, unrolled_run

        raise_if_not_unrollable(simulator)
        unrolled_run(simulator, stop_time)
    clock = _lap(steps, "compile", clock)
    try:
        result = advance(simulator, stop_time, show_progress)
    except KeyboardInterrupt as exc:
        raise interrupted(exc, out, diagram.flat, stop_time) from None
    clock = _lap(steps, "run", clock)

    columns = _csv_columns(diagram.flat, result)
    grid = output_grid(result, diagram.flat, args.output_interval_s)
    rows = len(result.time) if grid is None else len(grid)
    size = estimated_csv_bytes(result, columns) * rows // max(1, len(result.time))
    if grid is not None and args.output_interval_s is None:
        print(f"note: results.csv has {rows} rows, every {grid[1] - grid[0]:g} s (of {len(result.time)} recorded "
              "samples; --output-interval-s 0 writes them all)", file=sys.stderr, flush=True)
    if size > LARGE_CSV_BYTES:
        print(f"warning: {out / 'results.csv'} will be about {size / 1e6:.0f} MB "
              f"({rows} rows x {1 + sum(result[c].shape[1] for c in columns)} columns); writing it",
              file=sys.stderr, flush=True)
    csv_path = result.to_csv(out / "results.csv", columns, grid)
    plot_path = out / "plot.png"
    result.plot(list(signals), path=plot_path)
    _lap(steps, "writing", clock)

    print(summary(Run(model, build_options, diagram, options, result, signals, stop_time, steps, process_elapsed_s())))
    print(f"wrote     {csv_path}")
    print(f"wrote     {plot_path}")
    return 0


def _lap(steps: dict[str, float], name: str, since: float) -> float:
    now = time.perf_counter()
    steps[name] = now - since
    return now


def _options(args: argparse.Namespace, diagram: Diagram, signals: tuple[str, ...]) -> SimulationOptions:
    engine = args.engine
    if args.old_path is not None:
        print("warning: --path is deprecated and will be removed in the next release; use --engine",
              file=sys.stderr, flush=True)
        engine = engine or args.old_path
    whole_run = bool(args.whole_run or (args.method and args.method.lower() == "rk4"))
    values: dict[str, Any] = {"engine": engine or "auto", "rtol": args.rtol, "atol": args.atol, "jit": args.jit,
                              "whole_run": whole_run}
    if args.method:
        values["method"] = args.method
    if args.step_s is not None:
        values["step_s"] = args.step_s
    record = args.record or ("signals" if whole_run else "all")
    if record == "signals":
        values["record"] = default_record(diagram.flat, signals)
    elif record != "all":
        values["record"] = tuple(_comma_list(record))
    return SimulationOptions(**values)


def advance(simulator: Simulator, stop_time: float, show_progress: bool) -> SimulationResult:
    """Advance ``simulator`` to ``stop_time``, optionally showing progress on stderr.

    With progress the run is split at sample instants, which end an integration
    interval anyway, so the result is the same as in one call. On a terminal
    the progress is a bar (shown after a second); otherwise a plain line every
    :data:`PROGRESS_LINE_EVERY_S` seconds. A diagram without periodic blocks runs
    in one call, without progress.
    """
    start = simulator.time
    ends = (_sample_instants(simulator.flat, start, stop_time, PROGRESS_STEPS, simulator.unread_rates)
            if show_progress else [stop_time])
    if len(ends) == 1:
        return simulator.advance_to(stop_time)
    if not sys.stderr.isatty():
        lines = ProgressLines(start, stop_time)
        for end in ends:
            result = simulator.advance_to(end)
            lines.update(end)
        return result
    from tqdm import tqdm

    with tqdm(total=stop_time - start, unit="s", file=sys.stderr, delay=1.0, leave=False,
              bar_format="{l_bar}{bar}| {n:.3g}/{total:.3g} s [{elapsed}<{remaining}]") as bar:
        for end in ends:
            result = simulator.advance_to(end)
            bar.update(end - start - bar.n)
    return result


class ProgressLines:
    """Progress as plain lines (for logs and pipes): at most one every ``every_s`` of wall time."""

    def __init__(self, start: float, stop: float, every_s: Optional[float] = None, file: Any = None) -> None:
        self.start, self.stop = start, stop
        self.every_s = PROGRESS_LINE_EVERY_S if every_s is None else every_s
        self.file = file if file is not None else sys.stderr
        self.began = self.last = time.perf_counter()

    def update(self, t: float) -> None:
        now = time.perf_counter()
        if now - self.last < self.every_s or t >= self.stop:
            return
        self.last = now
        done = (t - self.start) / (self.stop - self.start) if self.stop > self.start else 1.0
        elapsed = now - self.began
        left = elapsed * (1 - done) / done if done > 0 else float("nan")
        print(f"progress  t = {t:.4g} of {self.stop:.4g} s ({100 * done:.0f} %), {elapsed:.0f} s elapsed, "
              f"about {left:.0f} s left", file=self.file, flush=True)


def output_grid(result: SimulationResult, flat: FlatSystem, interval_s: Optional[float]) -> Optional[np.ndarray]:
    """The instants of the rows of results.csv (None: every recorded sample).

    ``interval_s`` > 0 gives a grid with that step from the run's start, ending
    with the run's end; 0 every sample; None every sample up to
    :data:`CSV_ROWS_BY_DEFAULT` rows, else a grid of about that many rows whose
    step is a multiple of the fastest sample period (so rows land on sample
    instants, just after them).
    """
    _check_output_interval(interval_s)
    if result.time.size == 0:
        return None
    t = result.time
    start, end = float(t[0]), float(t[-1])
    if interval_s == 0 or end <= start:
        return None
    if interval_s is None:
        if t.size <= CSV_ROWS_BY_DEFAULT:
            return None
        step = (end - start) / CSV_ROWS_BY_DEFAULT
        periods = [float(r.period) for r in flat.rates]
        if periods:
            fastest = min(periods)
            step = fastest * np.ceil(step / fastest)
    else:
        step = float(interval_s)
    n = int(np.floor((end - start) / step * (1 + 1e-12)))
    grid = start + step * np.arange(n + 1)
    return grid if grid[-1] >= end else np.append(grid, end)


def _check_output_interval(interval_s: Optional[float]) -> None:
    if interval_s is not None and not (np.isfinite(interval_s) and interval_s >= 0):
        raise CommandLineError("the output interval must be a number >= 0", option="--output-interval-s",
                               expected="seconds between rows (0: every recorded sample)", found=interval_s)


def estimated_csv_bytes(result: SimulationResult, names: Sequence[str], sample_rows: int = 64) -> int:
    """Size of ``result.to_csv(path, names)`` estimated from a few formatted rows [bytes]."""
    n = len(result.time)
    if n == 0:
        return 0
    rows = np.unique(np.linspace(0, n - 1, min(n, sample_rows)).astype(int))
    values = [np.asarray(result.time)[rows].reshape(-1, 1)] + [np.asarray(result[c])[rows] for c in names]
    table = np.hstack([v.reshape(len(rows), -1) for v in values])
    per_row = sum(len(",".join(repr(float(x)) for x in row)) + 2 for row in table) / len(rows)
    return int(per_row * n)


def summary(run: Run) -> str:
    """The text ``blockrc simulate`` prints after a run."""
    flat, result = run.diagram.flat, run.result
    built = ", ".join(f"{k}={v!r}" for k, v in run.build_options.items())
    lines = [
        f"model     {run.model.path} (diagram {run.diagram.name!r}" + (f", build({built}))" if built else ")"),
        f"blocks    {_plural(len(flat.leaves), 'leaf block')} in {_plural(_count_subsystems(run.diagram), 'subsystem')}",
        f"timing    {_timing_summary(flat)}",
        f"engine    {result.engine} ({_integrator(run.options)})",
        f"run       {result.time[0]:g} .. {run.stop_time:g} s: {len(result.time)} samples, "
        f"{len(result.sample_instants)} sample instants",
        f"wall time {run.total_s:.3f} s since the command started ({format_steps(run.steps_s)})",
    ]
    if run.signals:
        lines.append(f"final values at t = {result.time[-1]:g} s:")
        width = max(len(s) for s in run.signals)
        for name in run.signals:
            lines.append(f"  {name:<{width}}  {_format_value(result[name][-1])}")
    return "\n".join(lines)


def interrupted(exc: KeyboardInterrupt, out: Path, flat: FlatSystem, stop_time: float) -> CommandInterrupted:
    """Write the results an interrupt kept (``exc.partial_result``) to ``out``; the note to show.

    Parameters
    ----------
    exc : KeyboardInterrupt
        The interrupt; the simulator attaches the results computed so far as
        ``partial_result`` (a :class:`~blockrc.simulation.SimulationResult`).
    out : Path
        The output folder (it exists).
    flat : FlatSystem
        The simulated diagram's flat view (for the CSV columns).
    stop_time : float
        The stop time asked for [s].

    Returns
    -------
    CommandInterrupted
        Raise it: ``main`` prints ``interrupted: <note>`` and exits with 130.
    """
    partial = getattr(exc, "partial_result", None)
    if partial is None or not len(partial.time):
        return CommandInterrupted("no results were kept")
    try:
        path = partial.to_csv(out / PARTIAL_CSV, _csv_columns(flat))
    except OSError as error:
        return CommandInterrupted(f"the results up to t = {partial.time[-1]:g} s could not be written "
                                  f"({os_error_text(error)})")
    return CommandInterrupted(f"wrote the results up to t = {partial.time[-1]:g} s (of {stop_time:g} s) to {path}")


# ---------------------------------------------------------------- helpers
def _output_folder(out: Path) -> Path:
    """Create the output folder (with its parents), or raise a CommandLineError naming --out."""
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / ".blockrc-write-test"
        probe.touch()
        probe.unlink()
    except OSError as exc:
        raise CommandLineError(
            "cannot write to the output folder", option="--out", found=str(out),
            reason=os_error_reason(exc), hint="give --out a folder you can write to",
        ) from exc
    return out


def _comma_list(text: str) -> list[str]:
    return [s.strip() for s in text.split(",") if s.strip()]


def _stop_time(given: Optional[float], model: ModelFile) -> float:
    stop = given if given is not None else (model.stop_time if model.stop_time is not None else DEFAULT_STOP_TIME)
    if not stop > 0 or stop == float("inf"):
        raise CommandLineError("stop time must be a positive number of seconds", option="--stop-time", found=stop)
    return float(stop)


def _selected_signals(given: Optional[list[str]], model: ModelFile, diagram: Diagram) -> tuple[str, ...]:
    flat = diagram.flat
    names = list(given) if given else list(model.signals)
    if not names:
        names = list(flat.outputs) or [s.name for s in flat.signals if s.leaf >= 0][:MAX_DEFAULT_SIGNALS]
    for name in names:
        try:
            flat.signal(name)
        except DiagramError as exc:
            block_outputs = [s.name for s in flat.signals if s.leaf >= 0]
            raise CommandLineError(
                "unknown signal",
                signal=name,
                model=str(model.path),
                expected="an exported output or a block output 'path.port'",
                outputs=", ".join(flat.outputs) or "none",
                block_outputs=", ".join(block_outputs[:12]) + (" ..." if len(block_outputs) > 12 else ""),
            ) from exc
    return tuple(names)


def _csv_columns(flat: FlatSystem, result: Optional[SimulationResult] = None) -> list[str]:
    """The CSV's columns after ``time``: the exported outputs, then every (recorded) block output."""
    names = list(flat.outputs) + [s.name for s in flat.signals if s.leaf >= 0]
    if result is None:
        return names
    kept = set(result.names)
    return [n for n in names if n in kept]


def _integrator(options: SimulationOptions) -> str:
    jit = ", C" if options.jit else ""
    if options.whole_run:
        return f"whole run compiled, RK4 step {options.step_s:g} s{jit}"
    method = f"{options.method}, " if options.method else ""
    return f"{method}rtol {options.rtol:g}, atol {options.atol:g}{jit}"


def _plural(n: int, noun: str) -> str:
    return f"{n} {noun}" if n == 1 else f"{n} {noun}s"


def _count_subsystems(diagram: Diagram) -> int:
    count, pending = 0, [diagram]
    while pending:  # a worklist: subsystems may nest deeper than Python's stack
        inner = [b for b in pending.pop().blocks if isinstance(b, Diagram)]
        count += len(inner)
        pending += inner
    return count


def _timing_summary(flat: FlatSystem) -> str:
    counts: Counter[str] = Counter()
    for leaf in flat.leaves:
        counts[timing_label(leaf.block)] += 1
    order = ["continuous"] + [sample_time_label(r) for r in flat.rates] + ["inherited", "constant"]
    return "; ".join(f"{counts[label]} {label}" for label in order if counts[label])


def _sample_instants(
    flat: FlatSystem, start: float, stop: float, steps: int, inside: frozenset[int] = frozenset()
) -> list[float]:
    """About ``steps`` sample instants spread over (start, stop), then ``stop``: hits of
    the rates that end integration intervals (not those in ``inside``, whose hits fall
    inside intervals), so splitting the run there changes nothing."""
    rates = [r for r in range(len(flat.rates)) if r not in inside]
    if not rates or not stop > start:
        return [stop]
    clock = flat.clock
    ends: list[float] = []
    for k in range(1, steps):
        target = Fraction(repr(start + (stop - start) * k / steps))
        tick = clock.ticks_at_or_after(target)
        t = clock.to_time(min(clock.next_hit(r, tick) for r in rates))
        if start < t < stop and (not ends or t > ends[-1]):
            ends.append(t)
    return ends + [stop]


def _format_value(value: np.ndarray) -> str:
    v = np.asarray(value, dtype=float).reshape(-1)
    if v.size == 1:
        return f"{v[0]:.6g}"
    return "[" + ", ".join(f"{x:.6g}" for x in v) + "]"
