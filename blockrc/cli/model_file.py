"""Deprecated: model files are loaded by :mod:`blockrc.model_file`.

This module re-exports :class:`~blockrc.model_file.ModelFile`,
:func:`~blockrc.model_file.load_model` and
:func:`~blockrc.model_file.parse_model_options` for one release and warns
when imported.
"""

from __future__ import annotations

from ..deprecation import warn_deprecated
from ..model_file import ModelFile, load_model, parse_model_options

warn_deprecated("blockrc.cli.model_file", "blockrc.model_file", stacklevel=2)

__all__ = ["ModelFile", "load_model", "parse_model_options"]
