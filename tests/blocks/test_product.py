"""Elementwise product and quotient."""

import numpy as np
import pytest

from blockrc import Clock, Constant, DiagramBuilder, Product, Sine, simulate
from blockrc.errors import NonFiniteValueError, ParameterError

from .conftest import run_both_paths


def test_product_and_quotient_elementwise():
    b = DiagramBuilder("top")
    a = b.add(Constant("a", [2.0, -3.0]))
    s = b.add(Sine("s", omega=[1.0, 2.0], bias=2.0))
    c = b.add(Constant("c", [4.0, 0.5]))
    p = b.add(Product("p", "**/"))
    b.connect(a.output("y"), p.input("u0"))
    b.connect(s.output("y"), p.input("u1"))
    b.connect(c.output("y"), p.input("u2"))
    r = run_both_paths(b.build(), 1.0)
    t = r.time[:, None]
    expected = np.array([2.0, -3.0]) * (2.0 + np.sin(np.array([1.0, 2.0]) * t)) / np.array([4.0, 0.5])
    assert np.max(np.abs(r["p.y"] - expected)) < 1e-14


def test_leading_divide_is_a_reciprocal():
    b = DiagramBuilder("top")
    c = b.add(Constant("c", [4.0, -0.25]))
    p = b.add(Product("p", "/"))
    b.connect(c.output("y"), p.input("u0"))
    r = run_both_paths(b.build(), 0.1)
    assert r["p.y"][-1].tolist() == [0.25, -4.0]


@pytest.mark.parametrize("path", ["compiled", "interpreted"])
def test_division_by_zero_names_the_block(path):
    b = DiagramBuilder("top")
    one = b.add(Constant("one", 1.0))
    clock = b.add(Clock("clock"))
    p = b.add(Product("ratio", "*/"))
    b.connect(one.output("y"), p.input("u0"))
    b.connect(clock.output("y"), p.input("u1"))
    with pytest.raises(NonFiniteValueError, match=r"(?s)not finite.*ratio"):
        simulate(b.build(), 1.0, engine=path)


@pytest.mark.parametrize(
    "ops, message",
    [("*+", r"(?s)ops must be a non-empty sequence of operators.*block: p.*characters from '\*/'"), ("", r"non-empty")],
)
def test_product_rejects_bad_operators(ops, message):
    with pytest.raises(ParameterError, match=message):
        Product("p", ops)
