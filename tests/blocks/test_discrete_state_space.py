"""Discrete-time state space."""

import control
import numpy as np
import pytest
from scipy.signal import dlsim

from blockrc import DiagramBuilder, DiscreteStateSpace, SequenceSource
from blockrc.errors import ParameterError

from .conftest import at_hits, run_both_paths

T = 0.1
A = np.array([[0.9, 0.2], [-0.1, 0.7]])
B = np.array([[1.0, 0.0], [0.5, 1.0]])
C = np.array([[1.0, -1.0]])
D = np.array([[0.0, 0.3]])


def response(block, u):
    b = DiagramBuilder("top")
    src = b.add(SequenceSource("src", u, block.sample_time.period_s, cyclic=False))
    b.add(block)
    b.connect(src.output("y"), block.input("u"))
    r = run_both_paths(b.build(), block.sample_time.period_s * (u.shape[1] - 1))
    return at_hits(r, f"{block.name}.y", block.sample_time.period_s, u.shape[1])


U = np.random.default_rng(3).normal(size=(2, 30))


def test_discrete_state_space_equals_dlsim():
    x0 = np.array([1.0, -2.0])
    y = response(DiscreteStateSpace("sys", A, B, C, D, period_s=T, x0=x0), U)
    _, y_ref, _ = dlsim((A, B, C, D, T), U.T, x0=x0)
    assert np.max(np.abs(y - y_ref)) < 1e-13


def test_accepts_a_discrete_control_state_space():
    sys = control.ss(A, B, C, D, T)
    block = DiscreteStateSpace("sys", sys)
    assert block.sample_time.period_s == T and block.outputs[0].depends_on == (0,)
    y = response(block, U)
    ref = control.forced_response(sys, np.arange(U.shape[1]) * T, U).outputs
    assert np.max(np.abs(y.ravel() - ref)) < 1e-13


def test_dt_true_takes_the_period_from_period_s():
    block = DiscreteStateSpace("sys", control.ss(A, B, C, 0, True), period_s=0.02)
    assert block.sample_time.period_s == 0.02 and block.outputs[0].depends_on == ()


def test_a_c2d_system_with_a_float_dt_matches_its_period():
    sysd = control.c2d(control.ss([[-1.0]], [[1.0]], [[1.0]], 0), 0.1)
    assert DiscreteStateSpace("sys", sysd, period_s=0.1).sample_time.period_s == 0.1


def test_stateless_discrete_state_space_is_a_sampled_gain():
    block = DiscreteStateSpace("k", np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((1, 0)), [[1.0, 2.0]], period_s=T)
    y = response(block, U)
    assert np.max(np.abs(y.ravel() - (U[0] + 2.0 * U[1]))) < 1e-15


@pytest.mark.parametrize(
    "args, kwargs, message",
    [
        ((A, B, C, D), {}, r"(?s)the sample period is not known.*block: sys.*expected: period_s"),
        ((control.ss(A, B, C, D),), {}, r"(?s)the system is continuous-time; this block is discrete.*dt = 0"),
        ((control.ss(A, B, C, D, True),), {}, r"(?s)the sample period is not known.*dt = True"),
        ((control.ss(A, B, C, D, 0.1),), dict(period_s=0.2), r"(?s)period_s differs from the system's sample time dt.*period_s = 0.2"),
        ((control.ss(A, B, C, D, 0.1), B), {}, r"(?s)give either a control.StateSpace or the matrices"),
        ((A,), dict(period_s=T), r"(?s)B and C are required"),
        ((A, B, C), dict(period_s=T, x0=[1.0]), r"(?s)x0 has the wrong size"),
    ],
)
def test_discrete_state_space_rejects_bad_arguments(args, kwargs, message):
    with pytest.raises(ParameterError, match=message):
        DiscreteStateSpace("sys", *args, **kwargs)
