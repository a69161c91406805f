"""Continuous-time state space."""

import control
import numpy as np
import pytest
from scipy.linalg import expm

from blockrc import DiagramBuilder, Sine, StateSpace, Step
from blockrc.errors import ParameterError

from .conftest import run_both_paths

A = np.array([[0.0, 1.0], [-4.0, -0.4]])
B = np.array([[0.0], [4.0]])
C = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
D = np.array([[0.0], [0.0], [0.5]])


def step_response_diagram(system_block, step_time=0.0):
    b = DiagramBuilder("top")
    s = b.add(Step("s", step_time))
    p = b.add(system_block)
    b.connect(s.output("y"), p.input("u"))
    return b.build()


def closed_form_step(t, A, B, C, D, x0):
    """y(t) = C (e^{At} x0 + A^{-1} (e^{At} - I) B) + D for a unit step at 0."""
    out = []
    for tk in t:
        E = expm(A * tk)
        x = E @ x0 + np.linalg.solve(A, (E - np.eye(A.shape[0])) @ B).ravel()
        out.append(C @ x + D.ravel())
    return np.array(out)


def test_state_space_step_response_equals_the_matrix_exponential():
    x0 = np.array([0.5, -1.0])
    r = run_both_paths(step_response_diagram(StateSpace("plant", A, B, C, D, x0=x0)), 5.0)
    expected = closed_form_step(r.time, A, B, C, D, x0)
    assert np.max(np.abs(r["plant.y"] - expected)) < 1e-9


def test_state_space_accepts_a_control_state_space():
    sys = control.ss(A, B, C, D)
    block = StateSpace("plant", sys)
    assert np.array_equal(block.parameters["A"], A) and np.array_equal(block.parameters["D"], D)
    assert block.outputs[0].depends_on == (0,)  # D != 0: feedthrough
    r = run_both_paths(step_response_diagram(block), 3.0)
    assert np.max(np.abs(r["plant.y"] - closed_form_step(r.time, A, B, C, D, np.zeros(2)))) < 1e-9


def test_state_space_output_against_control_forced_response():
    sys = control.ss([[-1.0, 2.0], [-3.0, -0.5]], [[1.0, 0.0], [0.0, 2.0]], [[1.0, -1.0]], 0)
    b = DiagramBuilder("top")
    u = b.add(Sine("u", omega=[1.0, 2.5]))
    p = b.add(StateSpace("plant", sys))
    b.connect(u.output("y"), p.input("u"))
    r = run_both_paths(b.build(), 4.0)
    t = np.linspace(0.0, 4.0, 2001)
    ref = control.forced_response(sys, t, np.sin(np.outer([1.0, 2.5], t))).outputs
    y = r.sample("plant.y", t).ravel()
    # forced_response holds the input linearly between samples: compare to its accuracy
    assert np.max(np.abs(y - ref)) < 1e-5


def test_state_space_without_states_is_a_gain():
    block = StateSpace("k", np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((1, 0)), [[2.0, -1.0]])
    assert str(block.sample_time) == "inherited"
    assert block.inputs[0].width == 2 and block.outputs[0].width == 1


def test_zero_d_means_no_feedthrough():
    assert StateSpace("p", A, B, C[:1]).outputs[0].depends_on == ()


@pytest.mark.parametrize(
    "args, kwargs, message",
    [
        ((control.ss(A, B, C, D, 0.1),), {}, r"(?s)the system is discrete-time; this block is continuous.*dt = 0.1"),
        ((control.ss(A, B, C, D), B), {}, r"(?s)give either a control.StateSpace or the matrices"),
        ((A,), {}, r"(?s)B and C are required.*block: plant"),
        ((np.ones((2, 3)), B, C), {}, r"(?s)A must be square.*shape \(2, 3\)"),
        ((A, np.ones((3, 1)), C), {}, r"(?s)B must have as many rows as A.*expected: 2 rows"),
        ((A, B, np.ones((1, 3))), {}, r"(?s)C must have as many columns as A.*expected: 2 columns"),
        ((A, B, C, np.ones((2, 2))), {}, r"(?s)D has the wrong shape.*expected: shape \(3, 1\)"),
        ((A, B, C), {"x0": [1.0, 2.0, 3.0]}, r"(?s)x0 has the wrong size.*expected: 2 values"),
        ((A, B, "C"), {}, r"(?s)C must be numeric"),
    ],
)
def test_state_space_rejects_bad_arguments(args, kwargs, message):
    with pytest.raises(ParameterError, match=message):
        StateSpace("plant", *args, **kwargs)
