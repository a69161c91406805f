"""docs/blocks.md and the block docstrings match the code."""

import doctest
import importlib
import re
from pathlib import Path

import casadi as ca
import pytest

import blockrc.blocks as library
from blockrc.framework.flat import classify

CATALOGUE = Path(__file__).resolve().parents[2] / "docs" / "blocks.md"
ROW = re.compile(r"^\| `(?P<name>[A-Za-z]+)\((?P<rest>.*)$")

_x, _u = ca.SX.sym("x"), ca.SX.sym("u")
#: One typical construction per block: the catalogue's timing column must name its sample time.
EXAMPLES = {
    "CasadiBlock": lambda: library.CasadiBlock("b", _x, inputs=_u, state=_x, derivative=_u - _x),
    "Clock": lambda: library.Clock("b"),
    "Constant": lambda: library.Constant("b", 1.0),
    "Delay": lambda: library.Delay("b", 2, 0.1),
    "Demux": lambda: library.Demux("b", 2),
    "DiscreteStateSpace": lambda: library.DiscreteStateSpace("b", 1.0, 1.0, 1.0, period_s=0.1),
    "DiscreteTransferFunction": lambda: library.DiscreteTransferFunction("b", [1.0], [1.0, 0.5], period_s=0.1),
    "Enable": lambda: library.Enable("b", 0.1, 0.2),
    "FIR": lambda: library.FIR("b", [1.0, 2.0], 0.1),
    "Gain": lambda: library.Gain("b", 2.0),
    "Integrator": lambda: library.Integrator("b"),
    "InternalModel": lambda: library.InternalModel("b", 3, 0.1),
    "LagDifference": lambda: library.LagDifference("b", 0.1),
    "MovingAverage": lambda: library.MovingAverage("b", 0.1),
    "Mux": lambda: library.Mux("b", 2),
    "Product": lambda: library.Product("b"),
    "PythonFunction": lambda: library.PythonFunction("b", lambda t, u: u),
    "Saturation": lambda: library.Saturation("b"),
    "Selector": lambda: library.Selector("b", [0]),
    "SequenceSource": lambda: library.SequenceSource("b", [1.0, 2.0], 0.1),
    "Sine": lambda: library.Sine("b", omega=1.0),
    "StateSpace": lambda: library.StateSpace("b", -1.0, 1.0, 1.0),
    "Step": lambda: library.Step("b", 1.0),
    "Sum": lambda: library.Sum("b"),
    "TransferFunction": lambda: library.TransferFunction("b", [1.0], [1.0, 1.0]),
    "TransportDelay": lambda: library.TransportDelay("b", 0.1),
    "UnitDelay": lambda: library.UnitDelay("b", 0.1),
    "ZeroOrderHold": lambda: library.ZeroOrderHold("b", 0.1),
    "PulseTrain": lambda: library.PulseTrain("b", 1.0, 0.5),
    "DeadZone": lambda: library.DeadZone("b"),
    "Sign": lambda: library.Sign("b"),
    "CoulombFriction": lambda: library.CoulombFriction("b"),
    "Relay": lambda: library.Relay("b"),
    "HitCrossing": lambda: library.HitCrossing("b"),
}


def catalogue_rows():
    rows = {}
    for line in CATALOGUE.read_text().splitlines():
        match = ROW.match(line)
        if match:
            rows[match["name"]] = [cell.strip() for cell in line.strip().strip("|").split("|")]
    return rows


def test_catalogue_lists_exactly_the_library():
    assert set(catalogue_rows()) == set(library.__all__) == set(EXAMPLES)


@pytest.mark.parametrize("name", sorted(library.__all__))
def test_catalogue_timing_matches_the_block(name):
    timing = catalogue_rows()[name][-1]
    assert timing.lower().startswith(classify(EXAMPLES[name]())), f"{name}: {timing!r}"


@pytest.mark.parametrize("name", sorted(library.__all__))
def test_every_block_documents_ports_equations_and_timing(name):
    doc = getattr(library, name).__doc__
    for section in ("Ports", "Equations", "Timing", "Parameters"):
        assert section in doc, f"{name} docstring lacks {section}"


@pytest.mark.parametrize("module", sorted({getattr(library, n).__module__ for n in library.__all__}))
def test_block_docstring_examples_run(module):
    failures, _ = doctest.testmod(importlib.import_module(module), optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert failures == 0
