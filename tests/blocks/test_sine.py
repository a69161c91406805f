"""Sine-wave source."""

import math

import numpy as np
import pytest

from blockrc import DiagramBuilder, Integrator, Sine
from blockrc.errors import ParameterError

from .conftest import run_both_paths


def test_sine_matches_its_formula_and_integrates_to_a_cosine():
    b = DiagramBuilder("top")
    s = b.add(Sine("s", amplitude=[1.0, 2.0], frequency_hz=0.5, phase=[0.0, 0.3], bias=[0.0, 1.0]))
    i = b.add(Integrator("i", [0.0, 0.0]))
    b.connect(s.output("y"), i.input("u"))
    r = run_both_paths(b.build(), 3.0)
    t = r.time[:, None]
    w = math.pi
    expected = np.array([0.0, 1.0]) + np.array([1.0, 2.0]) * np.sin(w * t + np.array([0.0, 0.3]))
    assert np.max(np.abs(r["s.y"] - expected)) < 1e-14
    integral = np.array([0.0, 1.0]) * t + np.array([1.0, 2.0]) * (np.cos(np.array([0.0, 0.3])) - np.cos(w * t + np.array([0.0, 0.3]))) / w
    assert np.max(np.abs(r["i.y"] - integral)) < 1e-9


def test_sine_omega_is_the_angular_frequency():
    assert np.allclose(Sine("s", omega=3.0).parameters["omega"], 3.0)
    assert np.allclose(Sine("s", frequency_hz=2.0).parameters["omega"], 4 * math.pi)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(), r"(?s)give exactly one of frequency_hz and omega.*block: s"),
        (dict(frequency_hz=1.0, omega=2.0), r"(?s)give exactly one of frequency_hz and omega"),
        (dict(amplitude=[1.0, 2.0], omega=[1.0, 2.0, 3.0]), r"(?s)different lengths.*amplitude, omega"),
        (dict(omega=float("inf")), r"(?s)omega must be finite"),
    ],
)
def test_sine_rejects_bad_arguments(kwargs, message):
    with pytest.raises(ParameterError, match=message):
        Sine("s", **kwargs)
