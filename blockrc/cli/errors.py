"""Errors of the command line (members of the :class:`~blockrc.errors.BlockrcError` family)."""

from __future__ import annotations

from ..errors import BlockrcError


class ModelFileError(BlockrcError, ValueError):
    """A model file is missing, fails to load, or its ``build()`` is unusable."""


class CommandLineError(BlockrcError, ValueError):
    """A command-line value is invalid (unknown signal, bad option value, ...)."""
