"""n-step delay."""

import numpy as np
import pytest

from blockrc import Delay, DiagramBuilder, SequenceSource
from blockrc.errors import ParameterError

from .conftest import at_hits, run_both_paths


@pytest.mark.parametrize("n", [1, 3, 7])
def test_delay_shifts_a_sequence_by_n_samples(n):
    u = np.array([[1.0, 4.0, 2.0, -3.0, 0.5, 6.0, 7.0, -1.0, 2.5, 3.0], [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]])
    b = DiagramBuilder("top")
    src = b.add(SequenceSource("src", u, 0.2, cyclic=False))
    d = b.add(Delay("zn", n, 0.2, initial=[-9.0, -8.0]))
    b.connect(src.output("y"), d.input("u"))
    r = run_both_paths(b.build(), 0.2 * 9)
    y = at_hits(r, "zn.y", 0.2, 10)
    expected = np.hstack([np.tile([[-9.0], [-8.0]], (1, n)), u[:, : 10 - n]]).T
    assert np.array_equal(y, expected)


def test_delay_state_is_the_fifo():
    assert Delay("z3", 3, 0.1, initial=[1.0, 2.0]).initial_discrete_state.tolist() == [1.0, 2.0] * 3


@pytest.mark.parametrize(
    "n, kwargs, message",
    [
        (0, {}, r"(?s)n is too small.*block: zn.*expected: int >= 1.*found: 0"),
        (2.5, {}, r"(?s)n must be an integer.*found: 2.5"),
        (True, {}, r"(?s)n must be an integer"),
        (2, dict(initial=[1.0, 2.0], width=3), r"(?s)initial does not match the width"),
    ],
)
def test_delay_rejects_bad_arguments(n, kwargs, message):
    with pytest.raises(ParameterError, match=message):
        Delay("zn", n, 0.1, **kwargs)
