"""Lag difference (u(t) - u(t - T)) / T: the derivative of the moving average."""

import numpy as np
import pytest

from blockrc import DiagramBuilder, LagDifference, MovingAverage, Sine
from blockrc.errors import ParameterError

from .conftest import run_both_paths

W, T = 3.0, 0.25


def test_lag_difference_of_a_sine_and_the_moving_average_derivative():
    b = DiagramBuilder("top")
    s = b.add(Sine("s", omega=W))
    lag = b.add(LagDifference("lag", T, initial_history=lambda t: np.sin(W * t)))
    ma = b.add(MovingAverage("ma", T, initial_history=lambda t: np.sin(W * t), derivative_output=True))
    b.connect(s.output("y"), lag.input("u"))
    b.connect(s.output("y"), ma.input("u"))
    r = run_both_paths(b.build(), 2.0)
    t = r.time
    expected = (np.sin(W * t) - np.sin(W * (t - T))) / T
    assert np.max(np.abs(r["lag.y"].ravel() - expected)) < 1e-10
    assert np.max(np.abs(r["lag.y"] - r["ma.dy"])) < 1e-12


def test_lag_difference_with_zero_history():
    b = DiagramBuilder("top")
    s = b.add(Sine("s", omega=W, bias=1.0))
    lag = b.add(LagDifference("lag", T))
    b.connect(s.output("y"), lag.input("u"))
    r = run_both_paths(b.build(), 1.0)
    t = r.time
    # the input jumps from its zero history to 1 at t = 0, so y jumps at t = T: T is recorded
    # twice, first with the value just before the jump (u(0-) = 0), then just after
    left = np.zeros(t.size, dtype=bool)
    left[np.flatnonzero(t == T)[0]] = True
    past = np.where((t < T) | left, 0.0, 1.0 + np.sin(W * (t - T)))
    assert np.max(np.abs(r["lag.y"].ravel() - (1.0 + np.sin(W * t) - past) / T)) < 1e-10
    assert np.sum(t == T) == 2


@pytest.mark.parametrize(
    "lag, kwargs, message",
    [
        (0.0, {}, r"(?s)lag_s must be positive.*block: lag"),
        ("x", {}, r"(?s)lag_s must be a number"),
        (0.1, dict(initial_history=2.0), r"(?s)initial_history must be a function of time.*block: lag"),
        (0.1, dict(history_breakpoints=["a"]), r"(?s)history_breakpoints must be numeric"),
        (0.1, dict(width=0), r"(?s)width is too small"),
    ],
)
def test_lag_difference_rejects_bad_arguments(lag, kwargs, message):
    with pytest.raises(ParameterError, match=message):
        LagDifference("lag", lag, **kwargs)


def test_lag_difference_is_continuous_with_feedthrough_from_the_present_input():
    lag = LagDifference("lag", 0.1)
    assert str(lag.sample_time) == "continuous"
    assert lag.outputs[0].depends_on == (0,) and lag.delayed_inputs[0].delay_s == 0.1
