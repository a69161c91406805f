"""Clock source."""

import numpy as np

from blockrc import Clock, DiagramBuilder, Integrator

from .conftest import run_both_paths


def test_clock_is_time_and_integrates_to_half_t_squared():
    b = DiagramBuilder("top")
    c = b.add(Clock("clock"))
    i = b.add(Integrator("i"))
    b.connect(c.output("y"), i.input("u"))
    r = run_both_paths(b.build(), 2.0)
    assert np.array_equal(r["clock.y"].ravel(), r.time)
    assert np.allclose(r["i.y"].ravel(), 0.5 * r.time**2, rtol=0, atol=1e-10)
    assert str(Clock("c").sample_time) == "continuous"
