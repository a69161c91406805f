"""Step source."""

from fractions import Fraction

import numpy as np
import pytest

from blockrc import DiagramBuilder, Integrator, Step, ZeroOrderHold
from blockrc.errors import ParameterError

from .conftest import run_both_paths


def step_ramp(step_time=0.5, initial=0.0, final=2.0):
    b = DiagramBuilder("top")
    s = b.add(Step("s", step_time, initial=initial, final=final))
    i = b.add(Integrator("i", np.zeros(np.size(final))))
    b.connect(s.output("y"), i.input("u"))
    return b.build()


def test_step_switches_exactly_at_its_instant():
    r = run_both_paths(step_ramp(0.3, initial=-1.0, final=2.0), 1.0)
    assert 0.3 in r.events
    assert r.sample("s.y", [0.0, 0.2999999, 0.3, 0.9]).ravel().tolist() == [-1.0, -1.0, 2.0, 2.0]
    # the integral has its kink exactly at 0.3: -t before, -0.3 + 2 (t - 0.3) after
    t = r.time
    expected = np.where(t <= 0.3, -t, -0.3 + 2.0 * (t - 0.3))
    assert np.max(np.abs(r["i.y"].ravel() - expected)) < 1e-12


def test_step_vector_broadcasts_scalars():
    s = Step("s", 1.0, initial=0.0, final=[1.0, 2.0, 3.0])
    assert s.outputs[0].width == 3
    assert s.parameters["initial"].tolist() == [0.0, 0.0, 0.0]
    r = run_both_paths(step_ramp(1.0, initial=0.0, final=[1.0, 2.0, 3.0]), 2.0)
    assert np.allclose(r["i.y"][-1], [1.0, 2.0, 3.0], atol=1e-12)


def test_step_at_zero_is_constant_final():
    s = Step("s", 0, initial=5.0, final=7.0)
    assert str(s.sample_time) == "constant"
    r = run_both_paths(step_ramp(0, initial=5.0, final=7.0), 1.0)
    assert np.all(r["s.y"] == 7.0)


def test_step_time_is_exact_like_a_sample_time():
    # a step at 0.3 and a 0.1 s sampler: the sampler sees the new value at its hit 0.3
    b = DiagramBuilder("top")
    s = b.add(Step("s", 0.3))
    z = b.add(ZeroOrderHold("z", 0.1))
    b.connect(s.output("y"), z.input("u"))
    r = run_both_paths(b.build(), 0.5)
    assert r.sample("z.y", [0.2, 0.3, 0.4]).ravel().tolist() == [0.0, 1.0, 1.0]
    # a step at exactly 1/3 s lands on the same instant as the third hit of a 1/9 s sampler
    b = DiagramBuilder("top")
    s = b.add(Step("s", Fraction(1, 3)))
    z = b.add(ZeroOrderHold("z", Fraction(1, 9)))
    b.connect(s.output("y"), z.input("u"))
    r = run_both_paths(b.build(), 0.5)
    assert r.sample("z.y", [1 / 3]).ravel().tolist() == [1.0]
    assert sorted({float(e) for e in r.events if e.kind == "time"}) == [1 / 3]


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(step_time_s=-1.0), r"(?s)step_time_s must not be negative.*block: s.*found: -1.0"),
        (dict(step_time_s=float("nan")), r"(?s)step_time_s must be a finite number.*parameter: step_time_s"),
        (dict(step_time_s=1.0, initial=[0.0, 1.0], final=[1.0, 2.0, 3.0]), r"(?s)different lengths.*initial, final"),
        (dict(step_time_s=1.0, final="up"), r"(?s)final must be numeric.*block: s"),
    ],
)
def test_step_rejects_bad_arguments(kwargs, message):
    with pytest.raises(ParameterError, match=message):
        Step("s", **kwargs)
