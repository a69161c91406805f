"""Sequence source."""

import numpy as np
import pytest

from blockrc import DiagramBuilder, SequenceSource
from blockrc.errors import ParameterError, SampleTimeError

from .conftest import at_hits, hit_times, run_both_paths

VALUES = np.array([[1.0, 2.0, 3.0, 4.0], [-1.0, -2.0, -3.0, -4.0]])


def played(**kwargs):
    b = DiagramBuilder("top")
    b.add(SequenceSource("src", VALUES, 0.1, **kwargs))
    return b.build()


def test_cyclic_sequence_repeats():
    r = run_both_paths(played(), 1.0)
    assert np.array_equal(at_hits(r, "src.y", 0.1, 11), VALUES[:, np.arange(11) % 4].T)


def test_one_shot_sequence_holds_its_last_value():
    r = run_both_paths(played(cyclic=False), 1.0)
    assert np.array_equal(at_hits(r, "src.y", 0.1, 11), VALUES[:, np.minimum(np.arange(11), 3)].T)


def test_shift_and_offset():
    r = run_both_paths(played(shift=-1, offset_s=0.05), 1.0)
    assert np.array_equal(at_hits(r, "src.y", 0.1, 10, 0.05), VALUES[:, (np.arange(10) + 3) % 4].T)
    assert r.sample("src.y", 0.02).ravel().tolist() == [4.0, -4.0]  # before the first hit: the initial column
    r = run_both_paths(played(shift=6, cyclic=False), 0.3)
    assert np.array_equal(at_hits(r, "src.y", 0.1, 4), np.tile(VALUES[:, 3], (4, 1)))


def test_a_one_dimensional_sequence_is_one_signal():
    b = DiagramBuilder("top")
    b.add(SequenceSource("src", [5.0, 6.0], 0.25))
    r = run_both_paths(b.build(), 1.0)
    assert at_hits(r, "src.y", 0.25, 5).ravel().tolist() == [5.0, 6.0, 5.0, 6.0, 5.0]
    assert np.array_equal(hit_times(0.25, 5), np.array(r.events))


@pytest.mark.parametrize(
    "values, kwargs, message",
    [
        ([], {}, r"(?s)values must have shape \(width, N\).*block: src.*found: shape \(1, 0\)"),
        (np.ones((1, 2, 3)), {}, r"(?s)values must have shape \(width, N\).*shape \(1, 2, 3\)"),
        ([1.0, np.nan], {}, r"(?s)values must be finite"),
        ("abc", {}, r"(?s)values must be numeric"),
        ([1.0, 2.0], dict(shift=1.5), r"(?s)shift must be an integer.*found: 1.5"),
        ([1.0, 2.0], dict(shift=-1, cyclic=False), r"(?s)shift is too small.*expected: int >= 0"),
    ],
)
def test_sequence_source_rejects_bad_arguments(values, kwargs, message):
    with pytest.raises(ParameterError, match=message):
        SequenceSource("src", values, 0.1, **kwargs)


def test_sequence_source_rejects_a_bad_period():
    with pytest.raises(SampleTimeError, match=r"sample period must be positive"):
        SequenceSource("src", [1.0], 0.0)
