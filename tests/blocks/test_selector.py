"""Selector."""

import pytest

from blockrc import Constant, DiagramBuilder, Selector, simulate
from blockrc.errors import ParameterError, ShapeMismatchError

from .conftest import run_both_paths


def selected(values, indices, **kwargs):
    b = DiagramBuilder("top")
    c = b.add(Constant("c", values))
    s = b.add(Selector("sel", indices, **kwargs))
    b.connect(c.output("y"), s.input("u"))
    return b.build()


def test_selector_picks_reorders_and_repeats():
    r = run_both_paths(selected([10.0, 20.0, 30.0], [2, 0, 2]), 0.1)
    assert r["sel.y"][-1].tolist() == [30.0, 10.0, 30.0]
    r = run_both_paths(selected([10.0, 20.0, 30.0], 1, width=3), 0.1)
    assert r["sel.y"][-1].tolist() == [20.0]


def test_selector_index_beyond_an_inferred_width_is_an_error():
    with pytest.raises(ShapeMismatchError, match=r"(?s)index out of range for the input width.*sel.*expected: indices < 2"):
        simulate(selected([1.0, 2.0], [0, 2]), 0.1)


@pytest.mark.parametrize(
    "indices, kwargs, message",
    [
        ([0, 3], {"width": 3}, r"(?s)index out of range.*expected: indices < width = 3.*found: \[0, 3\]"),
        ([-1], {}, r"(?s)non-negative integers.*block: sel.*parameter: indices"),
        ([], {}, r"(?s)non-empty list"),
        ([0.5], {}, r"(?s)non-empty list of non-negative integers"),
        ([True], {}, r"(?s)non-negative integers"),
        (None, {}, r"(?s)indices must be an int or a list of ints.*found: None"),
        (1.5, {}, r"(?s)indices must be an int or a list of ints"),
    ],
)
def test_selector_rejects_bad_indices(indices, kwargs, message):
    with pytest.raises(ParameterError, match=message):
        Selector("sel", indices, **kwargs)
