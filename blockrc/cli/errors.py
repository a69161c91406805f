"""Errors of the command line (members of the :class:`~blockrc.errors.BlockrcError` family).

:class:`CommandInterrupted` is the one exception here that is not an error: a
``KeyboardInterrupt`` that carries a note for the ``interrupted`` line (where
the results computed so far were kept).
"""

from __future__ import annotations

import os
from typing import Optional

from ..errors import BlockrcError, ModelFileError

__all__ = ["CommandInterrupted", "CommandLineError", "ModelFileError", "os_error_reason", "os_error_text"]


class CommandLineError(BlockrcError, ValueError):
    """A command-line value is invalid (unknown signal, bad option value, ...)."""


class CommandInterrupted(KeyboardInterrupt):
    """Ctrl-C during a command, with a note for the user (what was kept, how to go on)."""

    def __init__(self, note: Optional[str] = None) -> None:
        super().__init__(note or "")
        self.note = note


def os_error_reason(exc: OSError) -> str:
    """The system's reason for an ``OSError``, in words (without the file name)."""
    if isinstance(exc, FileExistsError) and exc.filename is not None and os.path.isfile(exc.filename):
        return "a file is in the way of a folder"  # what mkdir(exist_ok=True) means by "File exists"
    return exc.strerror or str(exc) or type(exc).__name__


def os_error_text(exc: OSError) -> str:
    """An ``OSError`` in one line: the system's reason and the file(s) it concerns.

    Examples
    --------
    >>> os_error_text(NotADirectoryError(20, "Not a directory", "notes.txt/results.csv"))
    'Not a directory: notes.txt/results.csv'
    """
    names = [str(n) for n in (exc.filename, exc.filename2) if n is not None]
    reason = os_error_reason(exc)
    return f"{reason}: {' -> '.join(names)}" if names else reason
