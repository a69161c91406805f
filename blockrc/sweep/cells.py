"""Cells of a sweep: one set of parameter values, and its stable key.

A *cell* is a mapping ``name -> value`` (numbers, strings or booleans) that
fixes one run of a sweep. Its key is a hash of the canonical JSON of the cell
(names sorted, numbers normalised to Python ``int``/``float``), so the same
parameters give the same key in every process, on every machine and in every
later session: the results store uses it to know which cells are done.
"""

from __future__ import annotations

import hashlib
import json
import math
from typing import Any, Mapping

import numpy as np

from ..errors import ParameterError

#: Hex digits of a cell key (80 bits: no collision in any realistic sweep).
KEY_LENGTH = 20

Cell = dict[str, Any]


def normalise_value(name: str, value: Any) -> Any:
    """A cell value as a plain JSON-able Python scalar.

    Parameters
    ----------
    name : str
        The parameter's name (for the error).
    value : bool, int, float, str or numpy scalar
        The value.

    Raises
    ------
    ParameterError
        The value is not a finite scalar number, a string or a boolean.
    """
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, (bool, str)):
        return value
    if isinstance(value, int):
        return int(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ParameterError("sweep values must be finite", parameter=name, found=repr(value))
        return float(value)
    raise ParameterError(
        "a sweep value must be a scalar", parameter=name,
        expected="int, float, bool or str", found=f"{type(value).__name__}: {value!r}",
    )


def make_cell(values: Mapping[str, Any]) -> Cell:
    """A cell with its names sorted and its values normalised (:func:`normalise_value`)."""
    return {str(k): normalise_value(str(k), values[k]) for k in sorted(values)}


def canonical_json(cell: Mapping[str, Any]) -> str:
    """The canonical text of a cell: sorted names, no spaces, ``repr`` of floats."""
    return json.dumps(make_cell(cell), sort_keys=True, separators=(",", ":"), allow_nan=False)


def cell_key(cell: Mapping[str, Any]) -> str:
    """The stable key of a cell: the first :data:`KEY_LENGTH` hex digits of SHA-256.

    Examples
    --------
    >>> cell_key({"gamma": 0.1, "T": 0.5}) == cell_key({"T": 0.5, "gamma": 0.1})
    True
    >>> cell_key({"seed": 1}) == cell_key({"seed": 2})
    False
    """
    return hashlib.sha256(canonical_json(cell).encode()).hexdigest()[:KEY_LENGTH]
