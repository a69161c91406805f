"""The ``blockrc`` command line.

``blockrc <command> ...``; each command is one module of this package, listed in
:data:`blockrc.cli.main.COMMANDS`. See ``docs/cli.md``.
"""

from .main import COMMANDS, main

__all__ = ["COMMANDS", "main"]
