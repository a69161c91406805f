"""Transport delay: exact to the solver tolerance for smooth signals."""

import numpy as np
import pytest

from blockrc import DiagramBuilder, Gain, Integrator, Sine, TransportDelay
from blockrc.errors import ParameterError

from .conftest import run_both_paths


def delayed_sine(delay_s, **kwargs):
    b = DiagramBuilder("top")
    s = b.add(Sine("s", omega=2.0))
    d = b.add(TransportDelay("dead", delay_s, **kwargs))
    b.connect(s.output("y"), d.input("u"))
    return b.build()


def test_transport_delay_of_a_sine_with_zero_history():
    r = run_both_paths(delayed_sine(0.3), 4.0)
    t = r.time
    expected = np.where(t < 0.3, 0.0, np.sin(2.0 * (t - 0.3)))
    assert np.max(np.abs(r["dead.y"].ravel() - expected)) < 1e-12
    dense = np.linspace(0.0, 4.0, 801)
    expected = np.where(dense < 0.3, 0.0, np.sin(2.0 * (dense - 0.3)))
    assert np.max(np.abs(r.sample("dead.y", dense).ravel() - expected)) < 1e-11


def test_transport_delay_with_an_initial_history_is_the_shifted_signal():
    r = run_both_paths(delayed_sine(0.75, initial_history=lambda t: np.sin(2.0 * t)), 3.0)
    assert np.max(np.abs(r["dead.y"].ravel() - np.sin(2.0 * (r.time - 0.75)))) < 1e-12


def test_transport_delay_of_an_integrated_signal_is_exact_to_the_solver_tolerance():
    # x' = sin t, x(0) = 0, so x = 1 - cos t; y = x(t - 0.5)
    b = DiagramBuilder("top")
    s = b.add(Sine("s", omega=1.0, bias=0.0))
    i = b.add(Integrator("i"))
    d = b.add(TransportDelay("dead", 0.5))
    b.connect(s.output("y"), i.input("u"))
    b.connect(i.output("y"), d.input("u"))
    r = run_both_paths(b.build(), 3.0)
    t = r.time
    expected = np.where(t < 0.5, 0.0, 1.0 - np.cos(t - 0.5))
    assert np.max(np.abs(r["dead.y"].ravel() - expected)) < 1e-10


def test_delay_differential_equation_by_the_method_of_steps():
    # x'(t) = -x(t - 1), x = 1 for t <= 0: x = 1 - t, then 1 - t + (t-1)^2/2, then ... - (t-2)^3/6
    b = DiagramBuilder("top")
    x = b.add(Integrator("x", 1.0))
    d = b.add(TransportDelay("dead", 1.0, initial_history=lambda t: 1.0))
    g = b.add(Gain("minus", -1.0))
    b.connect(x.output("y"), d.input("u"))
    b.connect(d.output("y"), g.input("u"))
    b.connect(g.output("y"), x.input("u"))
    r = run_both_paths(b.build(), 3.0)
    t = r.time
    exact = 1.0 - t + np.where(t > 1, (t - 1) ** 2 / 2, 0.0) - np.where(t > 2, (t - 2) ** 3 / 6, 0.0)
    assert np.max(np.abs(r["x.y"].ravel() - exact)) < 1e-10


def test_transport_delay_has_no_feedthrough():
    assert TransportDelay("d", 0.1).outputs[0].depends_on == (1,)  # only the delayed read


@pytest.mark.parametrize(
    "delay, kwargs, message",
    [
        (0.0, {}, r"(?s)delay_s must be positive.*block: dead.*expected: > 0.*found: 0.0"),
        (-1.0, {}, r"(?s)delay_s must be positive"),
        (np.inf, {}, r"(?s)delay_s must be finite"),
        ("long", {}, r"(?s)delay_s must be a number"),
        (0.1, dict(initial_history=1.0), r"(?s)initial_history must be a function of time.*found: 1.0"),
        (0.1, dict(width=0), r"(?s)width is too small"),
    ],
)
def test_transport_delay_rejects_bad_arguments(delay, kwargs, message):
    with pytest.raises(ParameterError, match=message):
        TransportDelay("dead", delay, **kwargs)
