"""Zero-order hold, and a continuous plant behind it (exact discretisation)."""

import control
import numpy as np
import pytest
from scipy.signal import cont2discrete, dlsim

from blockrc import Clock, DiagramBuilder, Sine, StateSpace, ZeroOrderHold
from blockrc.errors import SampleTimeError

from .conftest import at_hits, hit_times, run_both_paths

A = np.array([[0.0, 1.0], [-4.0, -0.4]])
B = np.array([[0.0], [4.0]])
C = np.array([[1.0, 0.0]])
T = 0.1


def sampled_plant(offset_s=0.0):
    b = DiagramBuilder("top")
    u = b.add(Sine("u", omega=1.3, bias=0.2))
    z = b.add(ZeroOrderHold("zoh", T, offset_s))
    p = b.add(StateSpace("plant", A, B, C))
    b.connect(u.output("y"), z.input("u"))
    b.connect(z.output("y"), p.input("u"))
    return b.build()


def test_plant_behind_a_zoh_equals_scipy_exact_discretisation():
    n = 41
    r = run_both_paths(sampled_plant(), (n - 1) * T)
    tk = hit_times(T, n)
    Ad, Bd, Cd, Dd, _ = cont2discrete((A, B, C, np.zeros((1, 1))), T, method="zoh")
    _, y_ref, _ = dlsim((Ad, Bd, Cd, Dd, T), 0.2 + np.sin(1.3 * tk), t=tk)
    y = at_hits(r, "plant.y", T, n)
    assert np.max(np.abs(y - y_ref)) < 1e-10


def test_plant_behind_a_zoh_equals_control_c2d_with_an_offset():
    n, offset = 30, 0.05
    r = run_both_paths(sampled_plant(offset), offset + (n - 1) * T)
    tk = hit_times(T, n, offset)
    sysd = control.c2d(control.ss(A, B, C, 0), T, method="zoh")
    # the plant rests until the first hit at 0.05 (the ZOH shows 0 before it)
    ref = control.forced_response(sysd, np.arange(n) * T, 0.2 + np.sin(1.3 * tk)).outputs
    assert np.max(np.abs(at_hits(r, "plant.y", T, n, offset).ravel() - ref)) < 1e-10


def test_zoh_holds_between_hits_and_shows_zero_before_the_first():
    b = DiagramBuilder("top")
    c = b.add(Clock("clock"))
    z = b.add(ZeroOrderHold("zoh", 0.25, 0.1))
    b.connect(c.output("y"), z.input("u"))
    r = run_both_paths(b.build(), 1.0)
    t = np.array([0.0, 0.05, 0.1, 0.2, 0.35, 0.5, 0.85, 1.0])
    assert r.sample("zoh.y", t).ravel().tolist() == [0.0, 0.0, 0.1, 0.1, 0.35, 0.35, 0.85, 0.85]
    assert r.events == [0.1, 0.35, 0.6, 0.85]


def test_events_list_only_instants_where_a_block_hits():
    b = DiagramBuilder("top")
    c = b.add(Clock("clock"))
    z = b.add(ZeroOrderHold("zoh", 0.25, 0.1))
    b.connect(c.output("y"), z.input("u"))
    from blockrc import simulate

    assert simulate(b.build(), 1.0).events == [0.1, 0.35, 0.6, 0.85]


def test_zoh_is_elementwise_on_vectors():
    b = DiagramBuilder("top")
    s = b.add(Sine("s", omega=[1.0, 2.0]))
    z = b.add(ZeroOrderHold("zoh", 0.2))
    b.connect(s.output("y"), z.input("u"))
    r = run_both_paths(b.build(), 1.0)
    tk = hit_times(0.2, 6)
    assert np.max(np.abs(at_hits(r, "zoh.y", 0.2, 6) - np.sin(np.outer(tk, [1.0, 2.0])))) < 1e-15


@pytest.mark.parametrize(
    "period, offset, message",
    [
        (0.0, 0.0, r"(?s)sample period must be positive.*found: period = 0.0"),
        (-0.1, 0.0, r"(?s)sample period must be positive"),
        (0.1, 0.1, r"(?s)sample offset must lie in \[0, period\).*found: offset = 0.1"),
        (0.1, -0.01, r"(?s)sample offset must lie in \[0, period\)"),
    ],
)
def test_zoh_rejects_bad_sample_times(period, offset, message):
    with pytest.raises(SampleTimeError, match=message):
        ZeroOrderHold("zoh", period, offset)
