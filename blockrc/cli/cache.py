"""``blockrc cache info|clear``: the folder of compiled and traced artefacts.

``info`` prints where the cache is, how many entries it holds and how large it
is against its cap; ``clear`` removes every entry. See
:mod:`blockrc.simulation.cache` (location: ``$BLOCKRC_CACHE_DIR`` or the
platform's user cache folder; cap: ``$BLOCKRC_CACHE_MAX_MB``).
"""

from __future__ import annotations

import argparse
from typing import Sequence

HELP = "show (info) or empty (clear) the cache of compiled C and traced whole-run functions"
MODEL_OPTIONS = False


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare the arguments of ``blockrc cache``."""
    parser.add_argument("action", choices=("info", "clear"), help="info: location, entries, size; clear: remove all")


def run(args: argparse.Namespace, model_options: Sequence[str]) -> int:
    """Run ``blockrc cache``; returns the exit code."""
    from ..simulation import cache

    if args.action == "clear":
        folder = cache.cache_dir()
        removed = cache.clear()
        print(f"removed   {removed} file(s) from {folder}")
        return 0
    print(cache.info().format())
    return 0
