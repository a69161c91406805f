"""``blockrc report [MODEL] -o report.html``: a self-contained HTML stability report.

Computes the analysis of :mod:`blockrc.paper.analysis.stability_report` (condition (13) for
``r = 1..8`` and the exact inverse, the Kp range, a gain outside it with the
nominal loop simulated, Nyquist plots, the real loop's lifted map for
``gamma = 0.5``, seeds 0-4) and writes one HTML file with the figures embedded
as base64 PNG, viewable without network. The paper part is cached on disk
(``--no-cache`` recomputes it). With a model file, its diagram is linearised
(:func:`blockrc.analysis.linearize`; a sampled-data diagram into its exact
discrete equivalent) and a Bode and a Nyquist plot are added. A closed loop is
opened at the input port ``--open-at`` (default: the model's
``LINEARIZATION["open_at"]``) and its loop transfer function is plotted; with
``--input-at`` (or ``LINEARIZATION["input_at"]``) the wire into that port is cut
and the response from it to the exported outputs is plotted. The operating time is ``--at-time`` (default ``LINEARIZATION["time_s"]``, else 0).
``--name value`` after MODEL goes to the model's ``build()``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any, Sequence

from ..model_file import load_model, parse_model_options

HELP = "write a self-contained HTML stability report (condition (13), Kp range, Nyquist, lifted map)"
MODEL_OPTIONS = True


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the arguments of ``blockrc report``."""
    parser.add_argument("model", type=Path, nargs="?", help="optional model file to linearise (build() -> Diagram)")
    parser.add_argument("-o", "--output", type=Path, default=Path("report.html"), metavar="FILE",
                        help="HTML file to write (default %(default)s)")
    parser.add_argument("--seeds", type=int, default=5, metavar="N", help="uncertainty draws 0..N-1 (default 5)")
    parser.add_argument("--gamma", type=float, default=0.5, metavar="G", help="uncertainty level (default 0.5)")
    parser.add_argument("--open-at", metavar="PATH.PORT", default=None,
                        help="open the model's loop at this input port (default: the model's LINEARIZATION)")
    parser.add_argument("--input-at", metavar="PATH.PORT", default=None,
                        help="drive the model at this input port and plot the response to its outputs")
    parser.add_argument("--at-time", type=float, metavar="S", default=None,
                        help="operating time of the linearisation [s] (default: the model's LINEARIZATION, else 0)")
    parser.add_argument("--cache", action=argparse.BooleanOptionalAction, default=True,
                        help="reuse the cached paper analysis (default: on; --no-cache recomputes it)")
    parser.add_argument("--progress", action=argparse.BooleanOptionalAction, default=True,
                        help="progress bar on stderr (default: on)")


def run(args: argparse.Namespace, model_options: Sequence[str]) -> int:
    """Run ``blockrc report``."""
    import matplotlib

    from ..paper.analysis.stability_report import render_html, stability_report
    from .errors import CommandLineError

    matplotlib.use("Agg")  # the figures are written to the file, never shown
    diagram = None
    settings: dict[str, Any] = {}
    if args.model is not None:
        model = load_model(args.model)
        diagram = model.build(parse_model_options(model_options, model))
        settings = _linearization_settings(model)
    elif model_options or args.open_at or args.input_at or args.at_time is not None:
        raise CommandLineError("model options, --open-at, --input-at and --at-time need a model file",
                               found=" ".join(list(model_options) + [a for a in (args.open_at, args.input_at) if a]))
    if args.open_at or args.input_at:  # the command line replaces the model's choice
        settings = {k: v for k, v in settings.items() if k in ("time_s", "outputs")}
    open_at = args.open_at if args.open_at is not None else settings.get("open_at")
    input_at = args.input_at if args.input_at is not None else settings.get("input_at")
    time_s = args.at_time if args.at_time is not None else float(settings.get("time_s", 0.0))
    start = time.perf_counter()
    rep = stability_report(seeds=range(args.seeds), gamma=args.gamma, model=diagram, progress=args.progress,
                           open_at=open_at, input_at=input_at, time_s=time_s, outputs=settings.get("outputs", ()),
                           use_cache=args.cache)
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(render_html(rep), encoding="utf-8")
    print(f"wrote {args.output} ({args.output.stat().st_size / 1024:.0f} KiB) in {time.perf_counter() - start:.1f} s")
    if rep.cache_file is not None:
        print(f"paper analysis cached in {rep.cache_file}")
    return 0


def _linearization_settings(model: Any) -> dict[str, Any]:
    """The model file's ``LINEARIZATION`` dict (``open_at`` or ``input_at``, ``time_s``, ``outputs``), checked."""
    from .errors import CommandLineError

    settings = getattr(model.module, "LINEARIZATION", None) or {}
    unknown = set(settings) - {"open_at", "input_at", "time_s", "outputs"} if isinstance(settings, dict) else {"(not a dict)"}
    if unknown:
        raise CommandLineError("LINEARIZATION of the model file has unknown entries", model=str(model.path),
                               expected="a dict with 'open_at' or 'input_at' (str), 'time_s' (float), 'outputs' (list of str)", found=sorted(unknown))
    return dict(settings)
