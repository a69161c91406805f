"""Saturation."""

import numpy as np
import pytest

from blockrc import DiagramBuilder, Saturation, Sine
from blockrc.errors import ParameterError

from .conftest import run_both_paths


def saturated_sine(amplitude, lower, upper, **kwargs):
    b = DiagramBuilder("top")
    s = b.add(Sine("s", amplitude, omega=3.0))
    sat = b.add(Saturation("sat", lower, upper, **kwargs))
    b.connect(s.output("y"), sat.input("u"))
    return b.build()


def test_scalar_bounds_clip_a_sine():
    r = run_both_paths(saturated_sine(2.0, -0.5, 1.0), 2.0)
    expected = np.clip(2.0 * np.sin(3.0 * r.time), -0.5, 1.0)
    assert np.max(np.abs(r["sat.y"].ravel() - expected)) < 1e-15
    assert r["sat.y"].max() == 1.0 and r["sat.y"].min() == -0.5


def test_vector_bounds_and_infinite_bounds():
    r = run_both_paths(saturated_sine([2.0, 2.0], [-np.inf, -1.0], [0.5, np.inf]), 2.0)
    u = 2.0 * np.sin(3.0 * r.time)
    assert np.max(np.abs(r["sat.y"][:, 0] - np.minimum(u, 0.5))) < 1e-15
    assert np.max(np.abs(r["sat.y"][:, 1] - np.maximum(u, -1.0))) < 1e-15


def test_bounds_are_tunable():
    d = saturated_sine(2.0, -1.0, 1.0)
    ctx = d.create_context()
    ctx.set_parameter("sat", "upper", 0.25)
    r = run_both_paths(d, 1.0, context=ctx)
    assert r["sat.y"].max() == 0.25


@pytest.mark.parametrize(
    "lower, upper, kwargs, message",
    [
        (1.0, -1.0, {}, r"(?s)lower bound above upper bound.*block: sat.*lower=\[1.0\], upper=\[-1.0\]"),
        (np.nan, 1.0, {}, r"(?s)bounds must not be NaN"),
        ([-1.0, -2.0], [1.0, 2.0, 3.0], {}, r"(?s)different lengths.*lower, upper"),
        ([-1.0, -2.0], 1.0, {"width": 3}, r"(?s)different lengths.*width"),
        ("low", 1.0, {}, r"(?s)lower must be numeric"),
    ],
)
def test_saturation_rejects_bad_bounds(lower, upper, kwargs, message):
    with pytest.raises(ParameterError, match=message):
        Saturation("sat", lower, upper, **kwargs)
