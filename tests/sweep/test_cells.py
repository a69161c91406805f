"""Cell keys: stable across order, numpy types and processes; distinct for distinct cells."""

import subprocess
import sys

import numpy as np
import pytest

from blockrc.errors import ParameterError
from blockrc.sweep.cells import KEY_LENGTH, canonical_json, cell_key, make_cell


def test_key_ignores_order_and_numpy_types():
    a = cell_key({"gamma": 0.1, "T": 0.5, "seed": 3, "scheme": "rc"})
    b = cell_key({"scheme": "rc", "seed": np.int64(3), "T": np.float64(0.5), "gamma": 0.1})
    assert a == b and len(a) == KEY_LENGTH


def test_keys_differ_for_different_cells():
    keys = {cell_key({"gamma": g, "seed": s}) for g in (0.0, 0.05, 0.1) for s in range(5)}
    assert len(keys) == 15
    assert cell_key({"k": 1}) != cell_key({"k": 1.5}) != cell_key({"j": 1.5})


def test_key_is_the_same_in_another_process():
    cell = {"gamma": 0.35, "T": 0.45, "seed": 4, "scheme": "pid"}
    code = f"from blockrc.sweep.cells import cell_key; print(cell_key({cell!r}))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert out == cell_key(cell)


def test_canonical_json_is_sorted_and_compact():
    assert canonical_json({"b": 2, "a": 0.1}) == '{"a":0.1,"b":2}'
    assert list(make_cell({"z": 1, "a": 2})) == ["a", "z"]


@pytest.mark.parametrize("value", [float("nan"), float("inf"), [1, 2], None])
def test_bad_values_are_rejected(value):
    with pytest.raises(ParameterError, match="finite|scalar") as info:
        make_cell({"k": value})
    assert info.value.context["parameter"] == "k"
