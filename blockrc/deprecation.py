"""Old names kept for one release: each use warns with a ``DeprecationWarning``.

A package keeps a moved name by listing it in a module ``__getattr__``
(:func:`moved_attribute`); a renamed keyword argument goes through
:func:`renamed_keyword`. Both name the replacement in the warning.
"""

from __future__ import annotations

import importlib
import warnings
from typing import Any, Mapping, Optional


def warn_deprecated(old: str, new: str, stacklevel: int = 3) -> None:
    """Warn that ``old`` is deprecated in favour of ``new`` (removed in the next release)."""
    warnings.warn(f"{old} is deprecated and will be removed in the next release; use {new}",
                  DeprecationWarning, stacklevel=stacklevel)


def moved_attribute(package: str, name: str, moved: Mapping[str, str]) -> Any:
    """Resolve a moved name for a package's ``__getattr__``, warning once per use.

    Parameters
    ----------
    package : str
        The package asked, e.g. ``"blockrc.sweep"``.
    name : str
        The attribute asked.
    moved : mapping of str to str
        ``old name -> "new.module:new_name"``.

    Raises
    ------
    AttributeError
        ``name`` is not a moved name.
    """
    target = moved.get(name)
    if target is None:
        raise AttributeError(f"module {package!r} has no attribute {name!r}")
    module, _, new_name = target.partition(":")
    warn_deprecated(f"{package}.{name}", f"{module}.{new_name}")
    return getattr(importlib.import_module(module), new_name)


def renamed_keyword(kwargs: dict[str, Any], old: str, new: str, value: Optional[Any], where: str) -> Any:
    """Take the deprecated keyword ``old`` out of ``kwargs`` in place of ``new``.

    Parameters
    ----------
    kwargs : dict
        The caller's extra keywords; ``old`` is removed from it.
    old, new : str
        The deprecated and the current keyword.
    value : object or None
        The value given for ``new`` (None: not given).
    where : str
        The function, for the messages (e.g. ``"simulate"``).

    Returns
    -------
    object
        The value to use for ``new``.

    Raises
    ------
    TypeError
        Both keywords were given.
    """
    if old not in kwargs:
        return value
    old_value = kwargs.pop(old)
    if value is not None:
        raise TypeError(f"{where}() got both {new!r} and its deprecated name {old!r}; give only {new!r}")
    warn_deprecated(f"{where}({old}=...)", f"{where}({new}=...)", stacklevel=4)
    return old_value
