"""Gain: scalar, vector and matrix."""

import numpy as np
import pytest

from blockrc import Constant, DiagramBuilder, Gain, Integrator, Sine
from blockrc.errors import ParameterError, ShapeMismatchError

from .conftest import run_both_paths


def gain_of(value, gain, **kwargs):
    b = DiagramBuilder("top")
    c = b.add(Constant("c", value))
    g = b.add(Gain("g", gain, **kwargs))
    b.connect(c.output("y"), g.input("u"))
    return b.build()


def test_matrix_gain_is_a_matrix_product():
    K = np.array([[1.0, -2.0, 0.5], [3.0, 0.0, 1.0]])
    u = np.array([0.5, 1.5, -2.0])
    r = run_both_paths(gain_of(u, K), 0.1)
    assert np.allclose(r["g.y"][-1], K @ u, rtol=0, atol=1e-15)


def test_scalar_gain_infers_width_and_vector_gain_is_elementwise():
    r = run_both_paths(gain_of([1.0, 2.0, 3.0], -2.0), 0.1)
    assert r["g.y"][-1].tolist() == [-2.0, -4.0, -6.0]
    r = run_both_paths(gain_of([1.0, 2.0], [10.0, -1.0]), 0.1)
    assert r["g.y"][-1].tolist() == [10.0, -2.0]


def test_gain_in_a_feedback_loop_gives_an_exponential():
    # x' = -3 x, x(0) = 1 (an integrator closed through a gain), plus a sine input path
    b = DiagramBuilder("top")
    i = b.add(Integrator("i", 1.0))
    g = b.add(Gain("g", -3.0))
    s = b.add(Sine("s", omega=1.0))
    k = b.add(Gain("k", [[2.0]]))
    b.connect(i.output("y"), g.input("u"))
    b.connect(g.output("y"), i.input("u"))
    b.connect(s.output("y"), k.input("u"))
    r = run_both_paths(b.build(), 2.0)
    assert np.max(np.abs(r["i.y"].ravel() - np.exp(-3.0 * r.time))) < 1e-10
    assert np.max(np.abs(r["k.y"].ravel() - 2.0 * np.sin(r.time))) < 1e-14


def test_gain_is_tunable():
    d = gain_of([1.0, 2.0], [[1.0, 1.0]])
    ctx = d.create_context()
    ctx.set_parameter("g", "K", [[2.0, -1.0]])
    assert run_both_paths(d, 0.1, context=ctx)["g.y"][-1].tolist() == [0.0]


def test_matrix_gain_checks_the_source_width():
    with pytest.raises(ShapeMismatchError, match=r"(?s)g.*u"):
        gain_of([1.0, 2.0], np.eye(3))


@pytest.mark.parametrize(
    "gain, kwargs, message",
    [
        ("x", {}, r"(?s)gain must be numeric.*block: g.*parameter: gain"),
        (np.ones((1, 1, 1)), {}, r"(?s)gain must be a scalar, vector or matrix.*shape \(1, 1, 1\)"),
        (float("nan"), {}, r"(?s)gain must be finite"),
        ([], {}, r"(?s)gain must not be empty"),
        (np.eye(2), {"width": 3}, r"(?s)width does not match the gain.*expected: 2.*found: 3"),
        (2.0, {"width": 0}, r"(?s)width is too small.*found: 0"),
    ],
)
def test_gain_rejects_bad_arguments(gain, kwargs, message):
    with pytest.raises(ParameterError, match=message):
        Gain("g", gain, **kwargs)
