"""Mux, with Demux and Selector round trips."""

import numpy as np
import pytest

from blockrc import Clock, Constant, DiagramBuilder, Demux, Mux, Selector, Sine
from blockrc.errors import ParameterError, ShapeMismatchError

from .conftest import run_both_paths


def test_mux_demux_selector_round_trip():
    b = DiagramBuilder("top")
    c = b.add(Constant("c", [1.0, 2.0]))
    clock = b.add(Clock("clock"))
    s = b.add(Sine("s", omega=[1.0, 2.0, 3.0]))
    m = b.add(Mux("m", [2, 1, 3]))
    d = b.add(Demux("d", [3, 3]))
    sel = b.add(Selector("sel", [5, 0, 2, 2]))
    b.connect(c.output("y"), m.input("u0"))
    b.connect(clock.output("y"), m.input("u1"))
    b.connect(s.output("y"), m.input("u2"))
    b.connect(m.output("y"), d.input("u"))
    b.connect(m.output("y"), sel.input("u"))
    r = run_both_paths(b.build(), 1.0)
    t = r.time[:, None]
    full = np.hstack([np.tile([1.0, 2.0], (t.size, 1)), t, np.sin(np.array([1.0, 2.0, 3.0]) * t)])
    assert np.array_equal(r["m.y"], full)
    assert np.array_equal(r["d.y0"], full[:, :3]) and np.array_equal(r["d.y1"], full[:, 3:])
    assert np.array_equal(r["sel.y"], full[:, [5, 0, 2, 2]])


def test_mux_of_scalars_by_count():
    m = Mux("m", 3)
    assert m.input_names == ("u0", "u1", "u2") and m.outputs[0].width == 3


def test_mux_checks_source_widths():
    b = DiagramBuilder("top")
    c = b.add(Constant("c", [1.0, 2.0]))
    m = b.add(Mux("m", [1, 1]))
    b.connect(c.output("y"), m.input("u0"))
    b.connect(c.output("y"), m.input("u1"))
    with pytest.raises(ShapeMismatchError, match=r"(?s)m.*u0"):
        b.build()


@pytest.mark.parametrize(
    "widths, message",
    [
        ([], r"(?s)widths must not be empty.*block: m"),
        ([2, 0], r"(?s)widths is too small.*found: 0"),
        ([2, 1.5], r"(?s)widths must be an integer.*found: 1.5"),
        (0, r"(?s)widths is too small"),
        ("ab", r"(?s)widths must be an integer"),
        (None, r"(?s)widths must be a count or a list of widths"),
    ],
)
def test_mux_rejects_bad_widths(widths, message):
    with pytest.raises(ParameterError, match=message):
        Mux("m", widths)
