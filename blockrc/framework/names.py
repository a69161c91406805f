"""Names made into identifiers: for C, CasADi functions, FMU model identifiers and ports.

One sanitiser serves the generated CasADi functions, the compiled C files, the
exported FMUs' model identifiers and the ports of imported FMUs.
"""

from __future__ import annotations

import re

_NOT_IDENTIFIER = re.compile(r"[^A-Za-z0-9_]")
_UNDERSCORES = re.compile(r"_+")


def identifier(name: str, prefix: str = "_", squeeze: bool = False) -> str:
    """``name`` as an identifier of C, CasADi and Python: ASCII letters, digits, ``_``.

    Parameters
    ----------
    name : str
        Any name (surrounding white space is dropped).
    prefix : str
        Put in front of a result that starts with a digit; an empty result is
        ``prefix`` without its trailing underscores (or ``"_"``).
    squeeze : bool
        Also merge runs of underscores into one and drop leading and trailing ones.

    Returns
    -------
    str
        Every other character replaced by ``_``.

    Examples
    --------
    >>> identifier("tau[1]")
    'tau_1_'
    >>> identifier("3 tanks", prefix="m_", squeeze=True)
    'm_3_tanks'
    >>> identifier("rc/generator/ma2", squeeze=True)
    'rc_generator_ma2'
    """
    ident = _NOT_IDENTIFIER.sub("_", name.strip())
    if squeeze:
        ident = _UNDERSCORES.sub("_", ident).strip("_")
    if not ident:
        return prefix.rstrip("_") or "_"
    return prefix + ident if ident[0].isdigit() else ident
