"""Unit delay."""

import numpy as np
import pytest

from blockrc import Clock, DiagramBuilder, Sum, UnitDelay, ZeroOrderHold, Constant
from blockrc.errors import ParameterError

from .conftest import at_hits, hit_times, run_both_paths


def test_unit_delay_delays_a_sampled_signal_by_one_period():
    b = DiagramBuilder("top")
    c = b.add(Clock("clock"))
    z = b.add(ZeroOrderHold("zoh", 0.1))
    d = b.add(UnitDelay("z1", 0.1, initial=-1.0))
    b.connect(c.output("y"), z.input("u"))
    b.connect(z.output("y"), d.input("u"))
    r = run_both_paths(b.build(), 1.0)
    tk = hit_times(0.1, 11)
    assert at_hits(r, "z1.y", 0.1, 11).ravel().tolist() == [-1.0, *tk[:-1]]
    assert r.sample("z1.y", 0.05)[0, 0] == -1.0


def test_unit_delay_in_a_loop_is_an_accumulator():
    # x_{k+1} = x_k + 1 built from a sum and a unit delay (the delay breaks the loop)
    b = DiagramBuilder("top")
    one = b.add(Constant("one", [1.0, 2.0]))
    s = b.add(Sum("s", "++"))
    d = b.add(UnitDelay("z1", 0.5, initial=[0.0, 0.0]))
    b.connect(one.output("y"), s.input("u0"))
    b.connect(d.output("y"), s.input("u1"))
    b.connect(s.output("y"), d.input("u"))
    r = run_both_paths(b.build(), 5.0)
    y = at_hits(r, "z1.y", 0.5, 11)
    assert np.array_equal(y, np.outer(np.arange(11), [1.0, 2.0]))


def test_unit_delay_width_from_initial_or_width():
    assert UnitDelay("z", 0.1, initial=[1.0, 2.0]).outputs[0].width == 2
    assert UnitDelay("z", 0.1, initial=3.0, width=4).initial_discrete_state.tolist() == [3.0] * 4
    assert UnitDelay("z", 0.1).outputs[0].depends_on == ()


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(initial=[1.0, 2.0], width=3), r"(?s)initial does not match the width.*block: z.*expected: a scalar or 3 values"),
        (dict(width=0), r"(?s)width is too small"),
        (dict(initial="x"), r"(?s)initial must be numeric"),
        (dict(initial=[]), r"(?s)initial must not be empty"),
    ],
)
def test_unit_delay_rejects_bad_arguments(kwargs, message):
    with pytest.raises(ParameterError, match=message):
        UnitDelay("z", 0.1, **kwargs)
