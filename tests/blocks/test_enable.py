"""Enable: a sampled gate."""

import numpy as np
import pytest

from blockrc import Clock, DiagramBuilder, Enable, Integrator, Sine
from blockrc.errors import ParameterError

from .conftest import at_hits, hit_times, run_both_paths


def gated(on_time, period=0.1, offset=0.0):
    b = DiagramBuilder("top")
    c = b.add(Clock("clock"))
    g = b.add(Enable("gate", period, on_time, offset))
    i = b.add(Integrator("i"))
    b.connect(c.output("y"), g.input("u"))
    b.connect(g.output("y"), i.input("u"))
    return b.build()


def test_gate_opens_at_the_hit_equal_to_on_time():
    r = run_both_paths(gated(0.3), 1.0)
    tk = hit_times(0.1, 11)
    assert at_hits(r, "gate.y", 0.1, 11).ravel().tolist() == [t if t >= 0.3 else 0.0 for t in tk]
    # the integrator sees the exact staircase: integral of the sampled clock after 0.3
    assert abs(r["i.y"][-1, 0] - 0.1 * sum(tk[3:10])) < 1e-11


def test_gate_between_hits_opens_at_the_next_hit():
    r = run_both_paths(gated(0.25, period=0.1, offset=0.05), 1.0)
    y = at_hits(r, "gate.y", 0.1, 10, 0.05).ravel()
    tk = hit_times(0.1, 10, 0.05)
    assert y.tolist() == [t if t >= 0.25 else 0.0 for t in tk]
    assert y[1] == 0.0 and y[2] == tk[2] == 0.25


def test_gate_on_vectors_and_tunable_on_time():
    b = DiagramBuilder("top")
    s = b.add(Sine("s", omega=[1.0, 2.0], bias=1.0))
    g = b.add(Enable("gate", 0.2, 0.4))
    b.connect(s.output("y"), g.input("u"))
    d = b.build()
    r = run_both_paths(d, 1.0)
    tk = hit_times(0.2, 6)
    expected = np.where(tk[:, None] >= 0.4, 1.0 + np.sin(np.outer(tk, [1.0, 2.0])), 0.0)
    assert np.max(np.abs(at_hits(r, "gate.y", 0.2, 6) - expected)) < 1e-15
    ctx = d.create_context()
    ctx.set_parameter("gate", "on_time_s", 0.8)
    assert np.all(run_both_paths(d, 1.0, context=ctx).sample("gate.y", 0.7) == 0.0)


@pytest.mark.parametrize(
    "on_time, message",
    [(np.nan, r"(?s)on_time_s must be finite.*block: gate"), ("soon", r"(?s)on_time_s must be a number")],
)
def test_enable_rejects_bad_on_times(on_time, message):
    with pytest.raises(ParameterError, match=message):
        Enable("gate", 0.1, on_time)
