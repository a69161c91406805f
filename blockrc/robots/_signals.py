"""Signal conversion and CasADi error wrapping for the arm."""

from __future__ import annotations

from contextlib import contextmanager
from typing import Any, Iterator

import casadi as ca
import numpy as np

from ..errors import BlockrcError, ParameterError, SymbolicError


def as_pair(value: Any, name: str) -> Any:
    """A 2-vector signal as a CasADi column (numbers become a DM).

    Parameters
    ----------
    value : casadi.SX, casadi.MX, casadi.DM or array_like
        Two entries.
    name : str
        Name of the signal, for the error message.

    Returns
    -------
    casadi.SX, casadi.MX or casadi.DM
        Shape ``(2, 1)``.
    """
    if not isinstance(value, (ca.SX, ca.MX, ca.DM)):
        try:
            value = ca.DM(np.asarray(value, dtype=float).reshape(-1))
        except (TypeError, ValueError, NotImplementedError) as exc:
            raise ParameterError(f"{name} must be numeric or a CasADi expression", parameter=name) from exc
    if value.numel() != 2:
        raise ParameterError(
            f"{name} must have two entries (one per joint)", parameter=name, expected="2 x 1", found=value.shape
        )
    return ca.reshape(value, 2, 1)


@contextmanager
def casadi_errors(builder: str) -> Iterator[None]:
    """Turn CasADi type clashes (SX with MX) into a SymbolicError.

    Parameters
    ----------
    builder : str
        Name of the builder, for the error message.

    Yields
    ------
    None
        Runs the body; blockrc errors pass through unchanged.
    """
    try:
        yield
    except BlockrcError:
        raise
    except (RuntimeError, NotImplementedError, TypeError) as exc:
        raise SymbolicError(
            f"cannot build {builder}",
            function=builder,
            hint="signals and parameters must not mix casadi.SX and casadi.MX",
        ) from exc
