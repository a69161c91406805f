"""Integrator."""

import numpy as np
import pytest

from blockrc import Constant, DiagramBuilder, Integrator, Step
from blockrc.errors import ParameterError

from .conftest import run_both_paths


def test_integrator_of_a_step_is_a_ramp():
    b = DiagramBuilder("top")
    s = b.add(Step("s", 0.25, initial=0.0, final=[2.0, -1.0]))
    i = b.add(Integrator("i", [1.0, 0.5]))
    b.connect(s.output("y"), i.input("u"))
    r = run_both_paths(b.build(), 2.0)
    t = r.time[:, None]
    ramp = np.array([1.0, 0.5]) + np.array([2.0, -1.0]) * np.maximum(t - 0.25, 0.0)
    assert np.max(np.abs(r["i.y"] - ramp)) < 1e-11
    assert np.allclose(r.state("i")[-1], [1.0 + 2.0 * 1.75, 0.5 - 1.75], rtol=0, atol=1e-11)


def test_integrator_initial_state_from_the_context():
    b = DiagramBuilder("top")
    c = b.add(Constant("c", 1.0))
    i = b.add(Integrator("i"))
    b.connect(c.output("y"), i.input("u"))
    d = b.build()
    ctx = d.create_context()
    ctx.set_continuous_state("i", [4.0])
    assert np.allclose(run_both_paths(d, 1.0, context=ctx)["i.y"][-1], [5.0], atol=1e-12)


def test_integrator_has_no_feedthrough():
    assert Integrator("i").outputs[0].depends_on == ()


@pytest.mark.parametrize(
    "x0, message",
    [
        ("zero", r"(?s)x0 must be numeric.*block: i"),
        ([[0.0, 1.0]], r"(?s)x0 must be a scalar or a vector.*shape \(1, 2\)"),
        ([0.0, float("inf")], r"(?s)x0 must be finite"),
        (None, r"(?s)x0 must be finite"),
        ([], r"(?s)x0 must not be empty"),
    ],
)
def test_integrator_rejects_bad_initial_states(x0, message):
    with pytest.raises(ParameterError, match=message):
        Integrator("i", x0)
