"""``blockrc export MODEL.py``: write a model file's diagram as a checked FMU.

The FMU type defaults to Co-Simulation when a block reads a delayed input
(Model Exchange cannot carry delay history: the importer's solver owns the
steps), else Model Exchange. The model file may define ``FMU_EXPORT``, a dict of keywords for
:func:`blockrc.fmi.export.export_fmu` (``parameters``, ``units``, ``description``,
``output_derivatives``, ``stop_time_s``, ``step_size_s``, ``quantities``). The FMU is validated
before it is written (FMPy validation, a run through FMPy, comparison with
blockrc); ``--no-validate`` skips that.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any, Sequence

from ..fmi.export import SolverSettings, export_fmu
from ..framework.diagram import Diagram
from ..model_file import load_model, parse_model_options

HELP = "export a model file as an FMU (FMI 2/3, ME, CS or both), checked against blockrc"
MODEL_OPTIONS = True


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the arguments of ``blockrc export``."""
    parser.add_argument("model", type=Path, help="model file (Python, defines build() returning a Diagram)")
    parser.add_argument("--fmi-version", type=int, choices=(2, 3), default=2, help="FMI version (default 2)")
    parser.add_argument("--fmi-type", choices=("me", "cs", "both"), default=None,
                        help="me: Model Exchange, cs: Co-Simulation, both: one FMU with both (default: cs when the "
                        "diagram reads delayed inputs, which Model Exchange cannot carry, else me)")
    parser.add_argument("-o", "--output", type=Path, required=True, metavar="FILE.fmu", help="the FMU to write")
    parser.add_argument("--solver", choices=("dopri5", "rk4"), default="dopri5",
                        help="co-simulation solver: adaptive Dormand-Prince 5(4) (default) or fixed-step RK4")
    parser.add_argument("--rtol", type=float, default=SolverSettings.rtol, help="DOPRI5 relative tolerance")
    parser.add_argument("--atol", type=float, default=SolverSettings.atol, help="DOPRI5 absolute tolerance")
    parser.add_argument("--fixed-step", type=float, default=SolverSettings.fixed_step_s, metavar="S",
                        help="RK4 step [s]")
    parser.add_argument("--no-validate", dest="validate", action="store_false",
                        help="skip the checks before writing (not recommended)")
    parser.epilog = "Further --name value arguments after MODEL are passed to the model's build(name=value)."


def default_fmi_type(diagram: Diagram) -> str:
    """``"cs"`` when a block reads a delayed input (Model Exchange cannot carry it), else ``"me"``."""
    return "cs" if any(leaf.block.delayed_inputs for leaf in diagram.flat.leaves) else "me"


def run(args: argparse.Namespace, model_options: Sequence[str]) -> int:
    """Export and print what was checked."""
    model = load_model(args.model)
    diagram = model.build(parse_model_options(model_options, model))
    keywords: dict[str, Any] = dict(getattr(model.module, "FMU_EXPORT", {}) or {})
    solver = SolverSettings(args.solver, args.rtol, args.atol, args.fixed_step)
    fmi_type = args.fmi_type or default_fmi_type(diagram)
    if args.fmi_type is None:
        why = "it reads delayed inputs" if fmi_type == "cs" else "it reads no delayed input"
        print(f"FMU type  {'Co-Simulation' if fmi_type == 'cs' else 'Model Exchange'} ({why}; --fmi-type chooses)")
    start = time.perf_counter()
    report = export_fmu(diagram, args.output, args.fmi_version, fmi_type, solver=solver,
                        validate=args.validate, **keywords)
    kind = " and ".join({"me": "Model Exchange", "cs": "Co-Simulation"}[i] for i in report.interfaces)
    print(f"wrote {report.path} (FMI {report.fmi_version}, {kind}, identifier {report.identifier}) "
          f"in {time.perf_counter() - start:.1f} s")
    print(f"  event functions: {report.rate_sets}, delayed reads: {report.delays}, "
          f"event indicators: {report.indicators}, time events: {report.time_events}")
    for name, value in report.checks.items():
        print(f"  {name}: {value}")
    for warning in report.warnings:
        print(f"  warning: {warning}")
    return 0
