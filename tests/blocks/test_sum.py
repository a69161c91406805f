"""Sum of signals with signs."""

import numpy as np
import pytest

from blockrc import Clock, Constant, DiagramBuilder, Integrator, Sine, Sum, simulate
from blockrc.errors import DiagramError, ParameterError, ShapeMismatchError

from .conftest import run_both_paths


def test_sum_with_signs():
    b = DiagramBuilder("top")
    a = b.add(Constant("a", [1.0, 2.0]))
    c = b.add(Constant("c", [10.0, 20.0]))
    s = b.add(Sine("s", omega=[1.0, 2.0]))
    total = b.add(Sum("total", "+-+"))
    b.connect(a.output("y"), total.input("u0"))
    b.connect(c.output("y"), total.input("u1"))
    b.connect(s.output("y"), total.input("u2"))
    r = run_both_paths(b.build(), 1.0)
    t = r.time[:, None]
    expected = np.array([1.0, 2.0]) - np.array([10.0, 20.0]) + np.sin(np.array([1.0, 2.0]) * t)
    assert np.max(np.abs(r["total.y"] - expected)) < 1e-14


def test_sum_closes_an_error_loop():
    # e = r - y, y' = e: y = 1 - exp(-t) for r = 1
    b = DiagramBuilder("top")
    ref = b.add(Constant("ref", 1.0))
    e = b.add(Sum("e", ["+", "-"]))
    y = b.add(Integrator("y"))
    b.connect(ref.output("y"), e.input("u0"))
    b.connect(y.output("y"), e.input("u1"))
    b.connect(e.output("y"), y.input("u"))
    r = run_both_paths(b.build(), 3.0)
    assert np.max(np.abs(r["y.y"].ravel() - (1.0 - np.exp(-r.time)))) < 1e-10


def test_leading_minus_negates():
    b = DiagramBuilder("top")
    c = b.add(Clock("clock"))
    s = b.add(Sum("s", "-"))
    b.connect(c.output("y"), s.input("u0"))
    r = run_both_paths(b.build(), 1.0)
    assert np.array_equal(r["s.y"].ravel(), -r.time)


def test_sum_inputs_of_different_widths_are_an_error():
    b = DiagramBuilder("top")
    a = b.add(Constant("a", [1.0, 2.0]))
    c = b.add(Constant("c", 1.0))
    s = b.add(Sum("s", "++"))
    b.connect(a.output("y"), s.input("u0"))
    b.connect(c.output("y"), s.input("u1"))
    with pytest.raises(ShapeMismatchError, match=r"(?s)same width.*block: (top/)?s.*u0, u1"):
        simulate(b.build(), 0.1)


def test_sum_with_a_declared_width_checks_it_at_build():
    b = DiagramBuilder("top")
    a = b.add(Constant("a", [1.0, 2.0]))
    c = b.add(Constant("c", [1.0, 2.0, 3.0]))
    s = b.add(Sum("s", "+-", width=2))
    b.connect(a.output("y"), s.input("u0"))
    b.connect(c.output("y"), s.input("u1"))
    with pytest.raises(ShapeMismatchError, match=r"(?s)s.*u1"):
        b.build()


@pytest.mark.parametrize(
    "signs, message",
    [
        ("+*", r"(?s)signs must be a non-empty sequence of operators.*block: s.*expected: characters from '\+-'"),
        ("", r"(?s)non-empty sequence"),
        (3, r"(?s)signs must be a string or a list.*found: 3"),
        (["+", "--"], r"(?s)non-empty sequence of operators"),
    ],
)
def test_sum_rejects_bad_signs(signs, message):
    with pytest.raises(ParameterError, match=message):
        Sum("s", signs)


def test_sum_ports_are_named_u0_u1():
    assert Sum("e", "+-+").input_names == ("u0", "u1", "u2")
    with pytest.raises(DiagramError, match=r"(?s)no such input port.*u3"):
        Sum("e", "+-+").input("u3")
