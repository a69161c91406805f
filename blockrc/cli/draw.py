"""``blockrc draw MODEL.py -o FILE``: draw a model's diagram with Graphviz.

The format follows the suffix of ``FILE``: ``.svg``, ``.png``, ``.pdf``, or
``.dot``/``.gv`` for the Graphviz source. The drawing itself is
:func:`blockrc.drawing.to_graphviz`.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Sequence

from ..drawing import FORMATS, render
from ..model_file import load_model, parse_model_options

HELP = "draw a model file's diagram (SVG, PNG, PDF or DOT, by the output suffix)"
MODEL_OPTIONS = True


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the arguments of ``blockrc draw``."""
    parser.add_argument("model", type=Path, help="model file (Python, defines build() returning a Diagram)")
    parser.add_argument(
        "-o", "--output", type=Path, metavar="FILE",
        help=f"output file, one of {', '.join(FORMATS)} (default: results/<model stem>/diagram.svg)",
    )
    parser.add_argument("--no-edge-labels", action="store_true", help="leave the wires unlabelled")
    parser.epilog = "Further --name value arguments after MODEL are passed to the model's build(name=value)."


def run(args: argparse.Namespace, model_options: Sequence[str]) -> int:
    """Run ``blockrc draw``; returns the exit code."""
    model = load_model(args.model)
    diagram = model.build(parse_model_options(model_options, model))
    output = args.output if args.output is not None else Path("results") / model.stem / "diagram.svg"
    path = render(diagram, output, edge_labels=not args.no_edge_labels)
    print(f"wrote {path}")
    return 0
