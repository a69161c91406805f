"""Continuous-time transfer function."""

import control
import numpy as np
import pytest

from blockrc import DiagramBuilder, Step, TransferFunction
from blockrc.errors import ParameterError

from .conftest import run_both_paths


def step_response(block, stop=4.0, step_time=0.0):
    b = DiagramBuilder("top")
    s = b.add(Step("s", step_time))
    h = b.add(block)
    b.connect(s.output("y"), h.input("u"))
    return run_both_paths(b.build(), stop)


def test_first_order_step_response_equals_the_closed_form():
    K, tau = 2.5, 0.4
    r = step_response(TransferFunction("lag", [K], [tau, 1.0]), stop=3.0, step_time=0.5)
    t = r.time
    expected = np.where(t < 0.5, 0.0, K * (1.0 - np.exp(-(t - 0.5) / tau)))
    assert np.max(np.abs(r["lag.y"].ravel() - expected)) < 1e-8


def test_second_order_step_response_equals_the_closed_form():
    wn, zeta = 3.0, 0.2
    r = step_response(TransferFunction("pt2", [wn**2], [1.0, 2 * zeta * wn, wn**2]), stop=5.0)
    t = r.time
    wd = wn * np.sqrt(1 - zeta**2)
    phi = np.arccos(zeta)
    expected = 1.0 - np.exp(-zeta * wn * t) * np.sin(wd * t + phi) / np.sqrt(1 - zeta**2)
    assert np.max(np.abs(r["pt2.y"].ravel() - expected)) < 1e-8


def test_biproper_lead_lag_has_feedthrough_and_jumps():
    # (s + 1) / (s + 4): step response 1/4 + (3/4) e^{-4t}
    block = TransferFunction("lead", [1.0, 1.0], [1.0, 4.0])
    assert block.outputs[0].depends_on == (0,)
    r = step_response(block, stop=2.0)
    t = r.time
    assert np.max(np.abs(r["lead.y"].ravel() - (0.25 + 0.75 * np.exp(-4.0 * t)))) < 1e-8


def test_accepts_a_control_transfer_function():
    sys = control.tf([2.5], [0.4, 1.0])
    block = TransferFunction("lag", sys)
    r = step_response(block, stop=2.0)
    assert np.max(np.abs(r["lag.y"].ravel() - 2.5 * (1.0 - np.exp(-r.time / 0.4)))) < 1e-8


def test_constant_transfer_function_is_a_gain():
    block = TransferFunction("k", [3.0], [2.0])
    assert str(block.sample_time) == "inherited"
    r = step_response(block, stop=0.5)
    assert np.allclose(r["k.y"], 1.5)


def test_leading_zeros_are_trimmed():
    block = TransferFunction("lag", [0.0, 0.0, 1.0], [0.0, 1.0, 1.0])
    assert block.parameters["A"].shape == (1, 1)


@pytest.mark.parametrize(
    "args, message",
    [
        (([1.0, 0.0, 0.0], [1.0, 1.0]), r"(?s)improper.*block: h.*expected: degree <= 1.*found: degree 2"),
        (([1.0],), r"(?s)den is required"),
        (([1.0], [0.0, 0.0]), r"(?s)den must not be zero"),
        ((control.tf([1.0], [1.0, -0.5], 0.1),), r"(?s)discrete-time; this block is continuous"),
        ((control.tf([[[1.0]], [[2.0]]], [[[1.0, 1.0]], [[1.0, 2.0]]]),), r"(?s)only single-input single-output.*found: 1 inputs, 2 outputs"),
        ((control.tf([1.0], [1.0, 1.0]), [1.0, 2.0]), r"(?s)give either a control.TransferFunction or num and den"),
        ((["a"], [1.0, 1.0]), r"(?s)num must be numeric"),
    ],
)
def test_transfer_function_rejects_bad_arguments(args, message):
    with pytest.raises(ParameterError, match=message):
        TransferFunction("h", *args)
