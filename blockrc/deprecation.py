"""Old names kept for one release: each use warns with a ``DeprecationWarning``.

A package keeps a moved name by listing it in a module ``__getattr__``
(:func:`moved_attribute`); a renamed keyword argument goes through
:func:`renamed_keywords`. Both name the replacement in the warning.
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
    warn_deprecated(f"{package}.{name}", f"{module}.{new_name}", stacklevel=4)
    return getattr(importlib.import_module(module), new_name)


def renamed_keywords(where: str, given: dict[str, Any], renames: Mapping[str, str]) -> dict[str, Any]:
    """Take the deprecated keywords of ``renames`` out of ``given`` (in place), one warning each.

    Parameters
    ----------
    where : str
        The function, for the messages (e.g. ``"simulate"``).
    given : dict
        The caller's extra keywords.
    renames : mapping of str to str
        ``old keyword -> new keyword``.

    Returns
    -------
    dict
        ``new keyword -> value`` for each old keyword that was given.
    """
    out = {}
    for old, new in renames.items():
        if old in given:
            warn_deprecated(f"{where}({old}=...)", f"{where}({new}=...)", stacklevel=4)
            out[new] = given.pop(old)
    return out


def required_value(where: str, name: str, value: Optional[Any], renamed: Mapping[str, Any]) -> Any:
    """The value of the argument ``name``, given as itself or under its deprecated name.

    Returns ``value`` when the deprecated name was not used (``None`` if neither
    was given: the caller's own check then names the argument).

    Raises
    ------
    TypeError
        Given both ways.
    """
    if name in renamed:
        if value is not None:
            raise TypeError(f"{where}() got {name!r} and its deprecated name; give only {name!r}")
        return renamed[name]
    return value


def no_other_keywords(where: str, given: Mapping[str, Any]) -> None:
    """Raise ``TypeError`` for a keyword left in ``given`` (neither current nor deprecated)."""
    if given:
        raise TypeError(f"{where}() got an unexpected keyword argument {sorted(given)[0]!r}")
