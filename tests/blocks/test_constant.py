"""Constant source."""

import numpy as np
import pytest

from blockrc import Constant, DiagramBuilder, Gain, Integrator
from blockrc.errors import ParameterError

from .conftest import run_both_paths


def test_constant_vector_feeds_an_integrator_and_is_tunable():
    b = DiagramBuilder("top")
    c = b.add(Constant("c", [2.0, -1.0]))
    i = b.add(Integrator("i", [0.0, 0.0]))
    b.connect(c.output("y"), i.input("u"))
    d = b.build()
    r = run_both_paths(d, 1.5)
    assert np.all(r["c.y"] == [2.0, -1.0])
    assert np.allclose(r["i.y"][-1], [3.0, -1.5], atol=1e-12)
    ctx = d.create_context()
    ctx.set_parameter("c", "value", [1.0, 4.0])
    assert np.allclose(run_both_paths(d, 1.0, context=ctx)["i.y"][-1], [1.0, 4.0], atol=1e-12)


def test_constant_scalar_has_width_one():
    c = Constant("c", 3.0)
    assert c.outputs[0].width == 1 and str(c.sample_time) == "constant"
    assert c.outputs[0].depends_on == ()


def test_constant_feeds_a_matrix_gain():
    b = DiagramBuilder("top")
    c = b.add(Constant("c", [1.0, 2.0]))
    g = b.add(Gain("g", [[1.0, 1.0], [0.0, 3.0], [-1.0, 0.5]]))
    b.connect(c.output("y"), g.input("u"))
    r = run_both_paths(b.build(), 0.1)
    assert np.allclose(r["g.y"][-1], [3.0, 6.0, 0.0], atol=1e-15)


@pytest.mark.parametrize(
    "value, message",
    [
        ("high", r"(?s)value must be numeric.*block: c"),
        ([[1.0, 2.0]], r"(?s)value must be a scalar or a vector.*shape \(1, 2\)"),
        (None, r"(?s)value must be finite"),
        (float("nan"), r"(?s)value must be finite"),
        ([], r"(?s)value must not be empty"),
    ],
)
def test_constant_rejects_bad_values(value, message):
    with pytest.raises(ParameterError, match=message):
        Constant("c", value)
