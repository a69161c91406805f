"""Discrete transfer function: equal to scipy.signal.lfilter."""

import control
import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from scipy.signal import lfilter

from blockrc import DiagramBuilder, DiscreteTransferFunction, SequenceSource
from blockrc.errors import ParameterError

from .conftest import at_hits, run_both_paths

T = 0.01


def filtered(block, u):
    u = np.atleast_2d(u)
    b = DiagramBuilder("top")
    src = b.add(SequenceSource("src", u, T, cyclic=False))
    b.add(block)
    b.connect(src.output("y"), block.input("u"))
    r = run_both_paths(b.build(), T * (u.shape[1] - 1))
    return at_hits(r, f"{block.name}.y", T, u.shape[1])


U = np.random.default_rng(7).normal(size=40)


def test_discrete_tf_equals_lfilter():
    b, a = [0.5, -0.2, 0.1], [2.0, -1.0, 0.3, 0.05]
    y = filtered(DiscreteTransferFunction("h", b, a, period_s=T), U).ravel()
    assert np.max(np.abs(y - lfilter(b, a, U))) < 1e-13


@settings(max_examples=20, deadline=None)
@given(
    b=st.lists(st.floats(-2.0, 2.0, allow_nan=False), min_size=1, max_size=5),
    poles=st.lists(st.floats(-0.9, 0.9, allow_nan=False), min_size=0, max_size=4),
)
def test_discrete_tf_equals_lfilter_on_random_stable_filters(b, poles):
    a = np.poly(poles) if poles else np.array([1.0])
    y = filtered(DiscreteTransferFunction("h", b, a, period_s=T), U).ravel()
    ref = lfilter(b, a, U)
    assert np.max(np.abs(y - ref)) < 1e-12 * max(1.0, np.max(np.abs(ref)))


def test_strictly_causal_tf_has_no_feedthrough_and_vectors_filter_elementwise():
    block = DiscreteTransferFunction("h", [0.0, 1.0], [1.0, -0.5], period_s=T, width=2)
    assert block.outputs[0].depends_on == ()
    u = np.random.default_rng(8).normal(size=(2, 25))
    y = filtered(block, u)
    assert np.max(np.abs(y - lfilter([0.0, 1.0], [1.0, -0.5], u, axis=1).T)) < 1e-14


def test_accepts_a_discrete_control_transfer_function():
    # 0.5 z / (z^2 - 0.3 z + 0.02) = 0.5 z^-1 / (1 - 0.3 z^-1 + 0.02 z^-2)
    sys = control.tf([0.5, 0.0], [1.0, -0.3, 0.02], T)
    block = DiscreteTransferFunction("h", sys)
    assert block.sample_time.period_s == T
    y = filtered(block, U).ravel()
    assert np.max(np.abs(y - lfilter([0.0, 0.5, 0.0], [1.0, -0.3, 0.02], U))) < 1e-14
    ref = control.forced_response(sys, np.arange(U.size) * T, U).outputs
    assert np.max(np.abs(y - ref)) < 1e-13


def test_a_c2d_transfer_function_matches_its_step_response():
    sysd = control.c2d(control.tf([1.0], [0.2, 1.0]), T, method="zoh")
    y = filtered(DiscreteTransferFunction("h", sysd), np.ones(30)).ravel()
    assert np.max(np.abs(y - (1.0 - np.exp(-np.arange(30) * T / 0.2)))) < 1e-13


def test_pure_gain_tf():
    y = filtered(DiscreteTransferFunction("h", [3.0], [2.0], period_s=T), U).ravel()
    assert np.max(np.abs(y - 1.5 * U)) < 1e-15


@pytest.mark.parametrize(
    "args, kwargs, message",
    [
        (([1.0], [0.0, 1.0]), dict(period_s=T), r"(?s)leading denominator coefficient a_0 must not be zero.*block: h"),
        (([1.0],), dict(period_s=T), r"(?s)den is required"),
        (([1.0], [1.0, -0.5]), {}, r"(?s)the sample period is not known"),
        ((control.tf([1.0, 0.0, 0.0], [1.0, -0.5], T),), {}, r"(?s)not causal.*expected: degree <= 1.*found: degree 2"),
        ((control.tf([1.0], [1.0, 1.0]),), {}, r"(?s)the system is continuous-time; this block is discrete"),
        ((control.tf([1.0], [1.0, -0.5], T), [1.0]), {}, r"(?s)give either a control.TransferFunction or num and den"),
        (([1.0], [1.0, -0.5]), dict(period_s=T, width=0), r"(?s)width is too small"),
        (([np.inf], [1.0]), dict(period_s=T), r"(?s)num must be finite"),
    ],
)
def test_discrete_tf_rejects_bad_arguments(args, kwargs, message):
    with pytest.raises(ParameterError, match=message):
        DiscreteTransferFunction("h", *args, **kwargs)
