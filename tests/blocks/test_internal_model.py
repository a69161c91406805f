"""Internal model 1 / (1 - z^-N): equal to scipy.signal.lfilter."""

import numpy as np
import pytest
from scipy.signal import lfilter

from blockrc import DiagramBuilder, InternalModel, SequenceSource, Sum
from blockrc.errors import ParameterError

from .conftest import at_hits, run_both_paths

T = 0.001


def modelled(block, u):
    u = np.atleast_2d(u)
    b = DiagramBuilder("top")
    src = b.add(SequenceSource("src", u, T, cyclic=False))
    b.add(block)
    b.connect(src.output("y"), block.input("u"))
    r = run_both_paths(b.build(), T * (u.shape[1] - 1))
    return at_hits(r, f"{block.name}.y", T, u.shape[1])


U = np.random.default_rng(11).normal(size=(2, 30))


@pytest.mark.parametrize("N", [1, 4, 7])
def test_internal_model_equals_lfilter(N):
    a = np.zeros(N + 1)
    a[0], a[N] = 1.0, -1.0
    y = modelled(InternalModel("im", N, T, width=2), U)
    assert np.max(np.abs(y - lfilter([1.0], a, U, axis=1).T)) < 1e-13


@pytest.mark.parametrize("N", [1, 5])
def test_delayed_internal_model_equals_lfilter(N):
    a = np.zeros(N + 1)
    a[0], a[N] = 1.0, -1.0
    b = np.zeros(N + 1)
    b[N] = 1.0
    block = InternalModel("im", N, T, delayed=True)
    assert block.outputs[0].depends_on == ()
    y = modelled(block, U[:1])
    assert np.max(np.abs(y.ravel() - lfilter(b, a, U[0]))) < 1e-13


def test_delayed_internal_model_breaks_a_feedback_loop():
    # y = z^-N/(1 - z^-N) e, e = r - y: a repetitive loop that settles on r in N steps
    N = 3
    b = DiagramBuilder("top")
    ref = b.add(SequenceSource("ref", [1.0, -2.0, 0.5], T))
    e = b.add(Sum("e", "+-"))
    im = b.add(InternalModel("im", N, T, delayed=True))
    b.connect(ref.output("y"), e.input("u0"))
    b.connect(im.output("y"), e.input("u1"))
    b.connect(e.output("y"), im.input("u"))
    r = run_both_paths(b.build(), T * 20)
    y = at_hits(r, "im.y", T, 21).ravel()
    # y_k = y_{k-N} + e_{k-N} = r_{k-N}: the loop learns the periodic reference after one period
    assert np.allclose(y[N:], np.tile([1.0, -2.0, 0.5], 7)[: 21 - N], rtol=0, atol=1e-15)


@pytest.mark.parametrize(
    "N, kwargs, message",
    [(0, {}, r"(?s)N is too small.*block: im.*found: 0"), (2.0, {}, r"(?s)N must be an integer"), (3, dict(width=0), r"width is too small")],
)
def test_internal_model_rejects_bad_arguments(N, kwargs, message):
    with pytest.raises(ParameterError, match=message):
        InternalModel("im", N, T, **kwargs)
