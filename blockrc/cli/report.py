"""``blockrc report [MODEL] -o report.html``: a self-contained HTML stability report.

Computes the analysis of :mod:`blockrc.analysis.report` (condition (13) for
``r = 1..8`` and the exact inverse, the Kp range, a gain outside it with the
nominal loop simulated, Nyquist plots, the real loop's lifted map for
``gamma = 0.5``, seeds 0-4) and writes one HTML file with the figures embedded
as base64 PNG, viewable without network. With a model file, its diagram is
linearised (:func:`blockrc.analysis.linearize`) and a Bode and a Nyquist plot
are added; ``--name value`` after MODEL goes to the model's ``build()``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Sequence

from .model_file import load_model, parse_model_options

HELP = "write a self-contained HTML stability report (condition (13), Kp range, Nyquist, lifted map)"
MODEL_OPTIONS = True


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the arguments of ``blockrc report``."""
    parser.add_argument("model", type=Path, nargs="?", help="optional model file to linearise (build() -> Diagram)")
    parser.add_argument("-o", "--output", type=Path, default=Path("report.html"), metavar="FILE",
                        help="HTML file to write (default %(default)s)")
    parser.add_argument("--seeds", type=int, default=5, metavar="N", help="uncertainty draws 0..N-1 (default 5)")
    parser.add_argument("--gamma", type=float, default=0.5, metavar="G", help="uncertainty level (default 0.5)")
    parser.add_argument("--progress", action=argparse.BooleanOptionalAction, default=True,
                        help="progress bar on stderr (default: on)")


def run(args: argparse.Namespace, model_options: Sequence[str]) -> int:
    """Run ``blockrc report``."""
    from ..analysis.report import render_html, stability_report
    from .errors import CommandLineError

    diagram = None
    if args.model is not None:
        model = load_model(args.model)
        diagram = model.build(parse_model_options(model_options, model))
    elif model_options:
        raise CommandLineError("model options need a model file", found=" ".join(model_options))
    start = time.perf_counter()
    rep = stability_report(seeds=range(args.seeds), gamma=args.gamma, model=diagram, progress=args.progress)
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(render_html(rep), encoding="utf-8")
    print(f"wrote {args.output} ({args.output.stat().st_size / 1024:.0f} KiB) in {time.perf_counter() - start:.1f} s")
    return 0
