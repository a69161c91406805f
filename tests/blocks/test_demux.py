"""Demux."""

import pytest

from blockrc import Constant, DiagramBuilder, Demux
from blockrc.errors import ParameterError, ShapeMismatchError

from .conftest import run_both_paths


def test_demux_splits_in_order():
    b = DiagramBuilder("top")
    c = b.add(Constant("c", [1.0, 2.0, 3.0, 4.0]))
    d = b.add(Demux("d", [1, 3]))
    b.connect(c.output("y"), d.input("u"))
    r = run_both_paths(b.build(), 0.1)
    assert r["d.y0"][-1].tolist() == [1.0] and r["d.y1"][-1].tolist() == [2.0, 3.0, 4.0]
    assert Demux("d", 3).output_names == ("y0", "y1", "y2")


def test_demux_checks_its_input_width():
    b = DiagramBuilder("top")
    c = b.add(Constant("c", [1.0, 2.0]))
    d = b.add(Demux("d", [2, 1]))
    b.connect(c.output("y"), d.input("u"))
    with pytest.raises(ShapeMismatchError, match=r"(?s)d.*u"):
        b.build()


def test_demux_rejects_bad_widths():
    with pytest.raises(ParameterError, match=r"(?s)widths is too small.*block: d"):
        Demux("d", [1, -1])
