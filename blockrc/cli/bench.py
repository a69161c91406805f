"""``blockrc bench``: run the benchmarks of a source checkout (``benchmarks/``).

The benchmarks are not part of the installed package: they live beside it in the
repository, with the peers (bdsim, PathSim) in the ``bench`` extra
(``pip install -e ".[bench]"``).  This command finds the ``benchmarks`` package
next to the installed ``blockrc`` (an editable install) or in the current folder,
and runs it with the same arguments as ``python -m benchmarks``; see
``docs/benchmarks.md``.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from pathlib import Path
from types import ModuleType
from typing import Optional

from .errors import CommandLineError

HELP = "time the paper's RC run against peers and a compiled floor; build, chain and profile sub-benchmarks"
MODEL_OPTIONS = False


def _checkout_roots() -> list[Path]:
    package_root = Path(__file__).resolve().parents[2]
    return [package_root, Path.cwd()]


def load_benchmarks() -> Optional[ModuleType]:
    """The ``benchmarks.cli`` module of the source checkout, or None if there is none."""
    for root in _checkout_roots():
        if (root / "benchmarks" / "cli.py").is_file():
            if str(root) not in sys.path:
                sys.path.insert(0, str(root))
            return importlib.import_module("benchmarks.cli")
    return None


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the arguments of ``blockrc bench`` (those of ``python -m benchmarks``)."""
    cli = load_benchmarks()
    if cli is not None:
        cli.add_arguments(parser)


def run(args: argparse.Namespace, model_options: list[str]) -> int:
    """Run the selected sub-benchmarks; 1 if a row misses the accuracy check."""
    cli = load_benchmarks()
    if cli is None:
        raise CommandLineError(
            "the benchmarks are not installed with the package", expected="a source checkout with benchmarks/",
            found=", ".join(str(r) for r in _checkout_roots()),
            hint="run from a clone of blockrc: pip install -e \".[bench]\" && blockrc bench",
        )
    return int(cli.run(args))
