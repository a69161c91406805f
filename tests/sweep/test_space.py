"""Grids and samples: the cells, their order, determinism, and errors."""

import itertools

import pytest

from blockrc.errors import ParameterError
from blockrc.sweep import ParameterGrid, ParameterSample, UniformRange
from blockrc.sweep.space import parse_axis, parse_value


def test_grid_is_the_cartesian_product_first_axis_slowest():
    grid = ParameterGrid({"T": [0.2, 0.5], "gamma": [0.0, 0.1, 0.2]}, fixed={"scheme": "rc"})
    cells = list(grid)
    assert len(grid) == len(cells) == 6
    assert cells == [{"T": t, "gamma": g, "scheme": "rc"} for t, g in itertools.product([0.2, 0.5], [0.0, 0.1, 0.2])]
    assert list(grid) == cells  # re-iterable


def test_sample_is_reproducible_and_prefix_stable():
    axes = {"k": UniformRange(1.0, 2.0), "n": [3, 4, 5]}
    small = list(ParameterSample(axes, size=5, seed=11))
    large = list(ParameterSample(axes, size=50, seed=11))
    assert large[:5] == small
    assert all(1.0 <= c["k"] <= 2.0 and c["n"] in (3, 4, 5) for c in large)
    assert {c["n"] for c in large} == {3, 4, 5}
    assert list(ParameterSample(axes, size=5, seed=12)) != small


def test_grid_rejects_a_range_and_empty_values():
    with pytest.raises(ParameterError, match="list of values, not a range"):
        ParameterGrid({"k": UniformRange(0.0, 1.0)})
    with pytest.raises(ParameterError, match="at least one value"):
        ParameterGrid({"k": []})
    with pytest.raises(ParameterError, match="both swept and fixed"):
        ParameterGrid({"k": [1]}, fixed={"k": 2})


def test_sample_size_must_be_positive():
    with pytest.raises(ParameterError, match="positive integer"):
        ParameterSample({"k": [1]}, size=0)


def test_parse_axis():
    assert parse_axis("scheme=pid,rc") == ("scheme", ("pid", "rc"))
    assert parse_axis("plant/gain.K=1,2.5") == ("plant/gain.K", (1, 2.5))
    assert parse_axis("k=0:2") == ("k", UniformRange(0.0, 2.0))
    assert parse_value(" 3 ") == 3 and parse_value("3.5") == 3.5 and parse_value("x") == "x"
    for bad in ("k", "=1,2", "k="):
        with pytest.raises(ParameterError, match="NAME=V1"):
            parse_axis(bad)
    with pytest.raises(ParameterError, match="low <= high"):
        parse_axis("k=2:1")


def test_a_value_repeated_in_a_grid_axis_is_kept_once():
    grid = ParameterGrid({"k": [1, 2, 1, 1.0], "s": ["a", "a"]})
    assert len(grid) == len(list(grid)) == 3  # 1 and 1.0 are different cells (as in their keys)
    assert [c["k"] for c in grid] == [1, 2, 1.0]
