"""FIR filter: equal to scipy.signal.lfilter."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st
from scipy.signal import lfilter

from blockrc import DiagramBuilder, FIR, SequenceSource
from blockrc.errors import ParameterError

from .conftest import at_hits, run_both_paths

T = 0.05


def filtered(h, u, **kwargs):
    """FIR of a played sequence u (shape (w, n)); the output at the n hits."""
    u = np.atleast_2d(u)
    b = DiagramBuilder("top")
    src = b.add(SequenceSource("src", u, T, cyclic=False))
    f = b.add(FIR("fir", h, T, width=u.shape[0], **kwargs))
    b.connect(src.output("y"), f.input("u"))
    r = run_both_paths(b.build(), T * (u.shape[1] - 1))
    return at_hits(r, "fir.y", T, u.shape[1])


coefficients = st.lists(st.floats(-2.0, 2.0, allow_nan=False), min_size=1, max_size=8)


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(h=coefficients, seed=st.integers(0, 2**16))
def test_fir_equals_lfilter_on_random_coefficients(h, seed):
    u = np.random.default_rng(seed).normal(size=25)
    y = filtered(h, u).ravel()
    ref = lfilter(h, [1.0], u)
    assert np.max(np.abs(y - ref)) < 1e-12 * max(1.0, np.max(np.abs(ref)))


def test_fir_on_vectors_filters_each_element():
    h = [0.25, 0.5, 0.25]
    u = np.random.default_rng(1).normal(size=(3, 20))
    y = filtered(h, u)
    assert np.max(np.abs(y - lfilter(h, [1.0], u, axis=1).T)) < 1e-14


def test_fir_initial_inputs_give_a_steady_start():
    h = [0.2, 0.3, 0.5]
    u = np.full(10, 2.0)
    y = filtered(h, u, initial_inputs=[2.0, 2.0]).ravel()
    assert np.allclose(y, 2.0, rtol=0, atol=1e-15)
    _, zi = lfilter(h, [1.0], [4.0, 1.0], zi=np.zeros(2))  # past inputs [4, 1]: same as lfilter with that history
    y = filtered(h, np.arange(6.0), initial_inputs=[4.0, 1.0]).ravel()
    assert np.max(np.abs(y - lfilter(h, [1.0], np.arange(6.0), zi=zi)[0])) < 1e-14


def test_fir_feedthrough_follows_h0():
    assert FIR("f", [0.0, 1.0], T).outputs[0].depends_on == ()
    assert FIR("f", [1.0, 1.0], T).outputs[0].depends_on == (0,)
    assert FIR("f", [2.0], T).initial_discrete_state.size == 0


@pytest.mark.parametrize(
    "h, kwargs, message",
    [
        ([], {}, r"(?s)coefficients must not be empty.*block: fir"),
        ([[1.0, 2.0]], {}, r"(?s)coefficients must be a scalar or a vector"),
        ([1.0, np.nan], {}, r"(?s)coefficients must be finite"),
        ([1.0, 2.0], dict(width=0), r"(?s)width is too small"),
        ([1.0, 2.0, 3.0], dict(initial_inputs=[1.0]), r"(?s)initial_inputs must hold the n past inputs.*expected: 2 x 1 = 2 values.*found: 1 values"),
    ],
)
def test_fir_rejects_bad_arguments(h, kwargs, message):
    with pytest.raises(ParameterError, match=message):
        FIR("fir", h, T, **kwargs)
