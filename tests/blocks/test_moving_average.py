"""Exact moving average M(s) = (1 - e^{-sT}) / (T s)."""

import numpy as np
import pytest

from blockrc import DiagramBuilder, MovingAverage, SequenceSource, Sine, Step
from blockrc.errors import ParameterError

from .conftest import at_hits, run_both_paths

W, T = 2.0, 0.4


def averaged_sine(**kwargs):
    b = DiagramBuilder("top")
    s = b.add(Sine("s", omega=W))
    ma = b.add(MovingAverage("ma", T, **kwargs))
    b.connect(s.output("y"), ma.input("u"))
    return b.build()


def test_moving_average_of_a_sine_equals_its_closed_form():
    r = run_both_paths(averaged_sine(derivative_output=True), 3.0)
    t = r.time
    start = np.where(t < T, 0.0, np.cos(W * (t - T)))  # the input is zero before t = 0
    expected = (np.where(t < T, 1.0, start) - np.cos(W * t)) / (W * T)
    assert np.max(np.abs(r["ma.y"].ravel() - expected)) < 1e-9
    dy = (np.sin(W * t) - np.where(t < T, 0.0, np.sin(W * (t - T)))) / T
    assert np.max(np.abs(r["ma.dy"].ravel() - dy)) < 1e-9


def test_moving_average_with_a_sine_history_is_the_stationary_average():
    d = averaged_sine(initial_history=lambda t: np.sin(W * t))
    expected0 = (np.cos(-W * T) - 1.0) / (W * T)
    assert abs(d.flat.leaf("top/ma").block.initial_continuous_state[0] - expected0) < 1e-14
    r = run_both_paths(d, 3.0)
    t = r.time
    assert np.max(np.abs(r["ma.y"].ravel() - (np.cos(W * (t - T)) - np.cos(W * t)) / (W * T))) < 1e-9


def test_moving_average_of_a_step_is_a_linear_ramp():
    b = DiagramBuilder("top")
    s = b.add(Step("s", 0.2, final=[1.0, -3.0]))
    ma = b.add(MovingAverage("ma", 0.5, width=2))
    b.connect(s.output("y"), ma.input("u"))
    r = run_both_paths(b.build(), 1.5)
    ramp = np.clip((r.time - 0.2) / 0.5, 0.0, 1.0)[:, None] * np.array([1.0, -3.0])
    assert np.max(np.abs(r["ma.y"] - ramp)) < 1e-10


def test_initial_history_mean_is_split_at_breakpoints():
    block = MovingAverage("ma", 1.0, initial_history=lambda t: 1.0 if t < -0.25 else 0.0, history_breakpoints=[-0.25])
    assert abs(block.initial_continuous_state[0] - 0.75) < 1e-12
    vector = MovingAverage("ma", 1.0, width=2, initial_history=lambda t: [1.0, 2.0])
    assert np.allclose(vector.initial_continuous_state, [1.0, 2.0])


@pytest.mark.parametrize(
    "window, kwargs, message",
    [
        (0.0, {}, r"(?s)window_s must be positive.*block: ma"),
        (0.5, dict(width=0), r"(?s)width is too small"),
        (0.5, dict(initial_history="zero"), r"(?s)initial_history must be a function of time"),
        (0.5, dict(width=2, initial_history=lambda t: [1.0, 2.0, 3.0]), r"(?s)initial_history returns the wrong number of values.*expected: 1 or 2 values"),
        (0.5, dict(initial_history=lambda t: 1.0 / 0.0), r"(?s)initial_history could not be evaluated.*ZeroDivisionError"),
    ],
)
def test_moving_average_rejects_bad_arguments(window, kwargs, message):
    with pytest.raises(ParameterError, match=message):
        MovingAverage("ma", window, **kwargs)


def test_moving_averages_of_a_staircase_are_b_spline_weights_at_the_hits():
    # u: a staircase of period T (a degree-0 spline). Each window-T average raises the spline degree by
    # one (paper Sec. 2.1); at the hits t_k: u_{k-1}, then the quadratic B-spline weights (1/2, 1/2),
    # then the cubic ones (1/6, 4/6, 1/6)
    Tw, n = 0.1, 12
    u = np.random.default_rng(5).normal(size=n)
    b = DiagramBuilder("top")
    src = b.add(SequenceSource("src", u, Tw, cyclic=False))
    m1 = b.add(MovingAverage("m1", Tw))
    m2 = b.add(MovingAverage("m2", Tw))
    m3 = b.add(MovingAverage("m3", Tw))
    b.connect(src.output("y"), m1.input("u"))
    b.connect(m1.output("y"), m2.input("u"))
    b.connect(m2.output("y"), m3.input("u"))
    r = run_both_paths(b.build(), Tw * (n - 1))
    padded = np.concatenate((np.zeros(3), u))  # u_j = 0 for j < 0
    k = np.arange(n) + 3
    assert np.max(np.abs(at_hits(r, "m1.y", Tw, n).ravel() - padded[k - 1])) < 1e-10
    assert np.max(np.abs(at_hits(r, "m2.y", Tw, n).ravel() - (padded[k - 2] + padded[k - 1]) / 2)) < 1e-10
    cubic = (padded[k - 3] + 4 * padded[k - 2] + padded[k - 1]) / 6
    assert np.max(np.abs(at_hits(r, "m3.y", Tw, n).ravel() - cubic)) < 1e-10
