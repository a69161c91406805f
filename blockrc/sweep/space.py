"""The parameter space of a sweep: a full grid, or a random sample of it.

Both specifications are lazy iterables of cells (see :mod:`.cells`): a grid of
10 000 cells is never held in memory as a list, and iterating twice gives the
same cells in the same order.
"""

from __future__ import annotations

import itertools
import json
from dataclasses import dataclass, field
from typing import Any, Iterator, Mapping, Sequence, Union

import numpy as np

from ..errors import ParameterError
from .cells import Cell, make_cell, normalise_value


@dataclass(frozen=True)
class UniformRange:
    """A continuous range ``[low, high]`` sampled uniformly (only in a :class:`ParameterSample`)."""

    low: float
    high: float

    def __post_init__(self) -> None:
        if not (np.isfinite(self.low) and np.isfinite(self.high) and self.low <= self.high):
            raise ParameterError("a range needs finite low <= high", expected="low <= high",
                                 found=f"{self.low}:{self.high}")


Values = Union[Sequence[Any], UniformRange]


def _checked_values(name: str, values: Values, distinct: bool = False) -> tuple[Any, ...]:
    if isinstance(values, UniformRange):
        raise ParameterError(
            "a grid needs a list of values, not a range", parameter=name,
            found=f"{values.low}:{values.high}", hint="use a sample for ranges, or list the values",
        )
    if isinstance(values, (str, bytes)) or not hasattr(values, "__iter__"):
        values = [values]
    out = tuple(normalise_value(name, v) for v in values)
    if distinct:  # as in the cell key: 1 and 1.0 differ, 1 and 1 do not
        out = tuple({json.dumps(v): v for v in out}.values())
    if not out:
        raise ParameterError("a sweep parameter needs at least one value", parameter=name)
    return out


@dataclass(frozen=True)
class ParameterGrid:
    """Every combination of the given values (a Cartesian product).

    Parameters
    ----------
    axes : mapping of str to sequence
        ``name -> values``. The first name varies slowest, so put the parameters
        that change the diagram's structure first: cells that share a diagram
        then come out next to each other. A value listed twice is kept once.
    fixed : mapping of str to value, optional
        Parameters with one value, added to every cell.

    Examples
    --------
    >>> grid = ParameterGrid({"T": [0.2, 0.5], "seed": [0, 1, 2]})
    >>> len(grid)
    6
    >>> next(iter(grid))
    {'T': 0.2, 'seed': 0}
    >>> len(ParameterGrid({"k": [1, 2, 1]}))
    2
    """

    axes: Mapping[str, Sequence[Any]]
    fixed: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        checked = {str(name): _checked_values(str(name), values, distinct=True) for name, values in self.axes.items()}
        overlap = set(checked) & set(self.fixed)
        if overlap:
            raise ParameterError("a parameter is both swept and fixed", parameter=sorted(overlap)[0])
        object.__setattr__(self, "axes", checked)
        object.__setattr__(self, "fixed", make_cell(self.fixed))

    def __len__(self) -> int:
        n = 1
        for values in self.axes.values():
            n *= len(values)
        return n

    def __iter__(self) -> Iterator[Cell]:
        names = list(self.axes)
        for combo in itertools.product(*self.axes.values()):
            yield make_cell({**self.fixed, **dict(zip(names, combo))})

    def describe(self) -> dict[str, Any]:
        """A JSON-able description (kind, axes, fixed)."""
        return {"kind": "grid", "axes": {k: list(v) for k, v in self.axes.items()}, "fixed": dict(self.fixed)}


@dataclass(frozen=True)
class ParameterSample:
    """``size`` random cells: each parameter drawn from its list or range.

    A list is sampled uniformly with replacement (a value listed twice is drawn
    twice as often; a cell drawn twice runs once in a sweep), a :class:`UniformRange`
    uniformly in ``[low, high]``. Cell ``i`` is drawn from
    ``numpy.random.default_rng([seed, i])``, so any cell can be regenerated on
    its own and the sample does not change when ``size`` grows.

    Parameters
    ----------
    axes : mapping of str to sequence or UniformRange
        ``name -> values``.
    size : int
        Number of cells.
    seed : int
        Seed of the sample.
    fixed : mapping of str to value, optional
        Parameters with one value, added to every cell.

    Examples
    --------
    >>> sample = ParameterSample({"k": UniformRange(0.0, 1.0), "n": [1, 2]}, size=3, seed=7)
    >>> len(list(sample)), list(sample) == list(sample)
    (3, True)
    """

    axes: Mapping[str, Values]
    size: int
    seed: int = 0
    fixed: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if isinstance(self.size, bool) or not isinstance(self.size, (int, np.integer)) or self.size < 1:
            raise ParameterError("the sample size must be a positive integer", parameter="size", found=repr(self.size))
        checked: dict[str, Values] = {}
        for name, values in self.axes.items():
            checked[str(name)] = values if isinstance(values, UniformRange) else _checked_values(str(name), values)
        object.__setattr__(self, "axes", checked)
        object.__setattr__(self, "fixed", make_cell(self.fixed))

    def __len__(self) -> int:
        return int(self.size)

    def __iter__(self) -> Iterator[Cell]:
        for i in range(int(self.size)):
            rng = np.random.default_rng([int(self.seed), i])
            values: dict[str, Any] = dict(self.fixed)
            for name, spec in self.axes.items():
                if isinstance(spec, UniformRange):
                    values[name] = float(rng.uniform(spec.low, spec.high))
                else:
                    values[name] = spec[int(rng.integers(len(spec)))]
            yield make_cell(values)

    def describe(self) -> dict[str, Any]:
        """A JSON-able description (kind, axes, size, seed, fixed)."""
        axes = {k: ({"low": v.low, "high": v.high} if isinstance(v, UniformRange) else list(v)) for k, v in self.axes.items()}
        return {"kind": "sample", "axes": axes, "size": int(self.size), "seed": int(self.seed), "fixed": dict(self.fixed)}


def parse_value(text: str) -> Any:
    """A value from the command line: an ``int``, else a ``float``, else the string."""
    text = text.strip()
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def parse_axis(text: str) -> tuple[str, Values]:
    """``"name=v1,v2,..."`` (a list) or ``"name=low:high"`` (a uniform range).

    Examples
    --------
    >>> parse_axis("gain.K=1,2.5")
    ('gain.K', (1, 2.5))
    >>> parse_axis("tau_s=0.1:0.5")
    ('tau_s', UniformRange(low=0.1, high=0.5))
    """
    name, sep, values = text.partition("=")
    name = name.strip()
    if not sep or not name or not values.strip():
        raise ParameterError("a swept parameter is NAME=V1,V2,... or NAME=LOW:HIGH", parameter="--param",
                             found=repr(text))
    if ":" in values and "," not in values:
        low, _, high = values.partition(":")
        try:
            bounds = float(low), float(high)
        except ValueError as exc:
            raise ParameterError("a range needs two numbers LOW:HIGH", parameter=name, found=repr(values)) from exc
        return name, UniformRange(*bounds)
    items = [v for v in values.split(",") if v.strip()]
    if not items:
        raise ParameterError("a swept parameter needs at least one value", parameter=name, found=repr(text))
    return name, tuple(parse_value(v) for v in items)
