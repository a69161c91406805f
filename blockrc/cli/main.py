"""Entry point of the ``blockrc`` command: sub-commands, errors, exit codes.

Each command is a module ``blockrc.cli.<name>`` that defines

``HELP`` : str
    One line for ``blockrc --help``.
``MODEL_OPTIONS`` : bool
    Whether unrecognised ``--name value`` arguments are passed on to the
    command as model options (see :mod:`blockrc.model_file`).
``add_arguments(parser)``
    Declares the command's arguments on its ``argparse`` sub-parser.
``run(args, model_options) -> int``
    Does the work and returns the exit code.

A new command is one such module plus one line in :data:`COMMANDS`.

Exit codes: 0 success; 2 a usage error, any
:class:`~blockrc.errors.BlockrcError` (printed as ``error: <message>`` with its
context), any ``OSError`` (one line: the reason and the file) or a
``sys.exit()`` called by model code while a command runs; 130 interrupted
(Ctrl-C: one line ``interrupted``, with what was kept). No traceback is printed
unless ``--debug`` is given. See ``docs/guarantees.md`` (G3).
"""

from __future__ import annotations

import argparse
import importlib
import sys
import traceback
from types import ModuleType
from typing import Optional, Sequence

from .. import __version__
from ..errors import BlockrcError
from .errors import os_error_text

#: Command name -> module implementing it.
COMMANDS: dict[str, str] = {
    "simulate": "blockrc.cli.simulate",
    "draw": "blockrc.cli.draw",
    "export": "blockrc.cli.export",
    "paper": "blockrc.cli.paper",
    "sweep": "blockrc.cli.sweep",
    "bench": "blockrc.cli.bench",
    "cache": "blockrc.cli.cache",
    "analyze": "blockrc.cli.analyze",
    "report": "blockrc.cli.report",
}

EXIT_OK = 0
EXIT_ERROR = 2
EXIT_INTERRUPTED = 130


def build_parser() -> tuple[argparse.ArgumentParser, dict[str, ModuleType], dict[str, argparse.ArgumentParser]]:
    """The top-level parser, the command modules and their sub-parsers."""
    parser = argparse.ArgumentParser(
        prog="blockrc",
        description="Block-diagram modelling and simulation for control engineers.",
        allow_abbrev=False,
    )
    parser.add_argument("--version", action="version", version=f"blockrc {__version__}")
    parser.add_argument("--debug", action="store_true", help="show the traceback of errors")
    # --debug is also accepted after the command; SUPPRESS keeps the top-level value.
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help="show the traceback of errors")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    modules: dict[str, ModuleType] = {}
    subparsers: dict[str, argparse.ArgumentParser] = {}
    for name, module_name in COMMANDS.items():
        module = importlib.import_module(module_name)
        p = sub.add_parser(name, help=module.HELP, description=module.HELP, parents=[common], allow_abbrev=False)
        module.add_arguments(p)
        modules[name] = module
        subparsers[name] = p
    return parser, modules, subparsers


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run the ``blockrc`` command line with ``argv`` (default ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit code (see the module docstring).
    """
    parser, modules, subparsers = build_parser()
    try:
        args, extra = parser.parse_known_args(argv)
        if args.command is None:
            parser.print_help(sys.stderr)
            return EXIT_ERROR
        module = modules[args.command]
        if extra and not getattr(module, "MODEL_OPTIONS", False):
            subparsers[args.command].error(f"unrecognized arguments: {' '.join(extra)}")
    except SystemExit as exc:  # argparse exits for --help, --version and usage errors
        return exc.code if isinstance(exc.code, int) else EXIT_ERROR
    try:
        return int(module.run(args, list(extra)))
    except BlockrcError as exc:
        return _fail(args, f"error: {exc}")
    except OSError as exc:
        return _fail(args, f"error: {os_error_text(exc)}")
    except SystemExit as exc:  # model code called sys.exit(): never a success
        return _fail(args, f"error: the model's code called sys.exit({exc.code!r}) while `blockrc {args.command}` ran"
                     "\n  hint: a model file returns its diagram from build(); it must not exit")
    except KeyboardInterrupt as exc:
        if args.debug:
            traceback.print_exc()
        note = getattr(exc, "note", None)
        print("interrupted" + (f": {note}" if note else ""), file=sys.stderr)
        return EXIT_INTERRUPTED


def _fail(args: argparse.Namespace, text: str) -> int:
    """Print ``text`` (and the traceback with ``--debug``) on stderr; the error exit code."""
    if args.debug:
        traceback.print_exc()
    print(text, file=sys.stderr)
    return EXIT_ERROR


if __name__ == "__main__":  # pragma: no cover - python -m blockrc.cli.main
    sys.exit(main())
