"""Units of exported variables: declared by blocks, carried along the wires (no compilation)."""

from __future__ import annotations

import pytest

from blockrc import DiagramBuilder, Gain, Integrator, Sum
from blockrc.blocks import LagDifference, MovingAverage, ZeroOrderHold
from blockrc.errors import ParameterError
from blockrc.paper.controller import rc_controller
from blockrc.fmi.export.units import base_exponents, derivative_unit, infer_signal_units, unit_name
from blockrc.fmi.export.variables import build_variables
from blockrc.framework.layout import Layout
from blockrc.framework.quantities import Quantities, Quantity, StatePart, as_quantity


def test_unit_names_parse_to_si_base_units_and_back() -> None:
    assert base_exponents("N.m.s/rad") == {"kg": 1, "m": 2, "s": -1, "rad": -1}
    assert base_exponents("1/s2") == {"s": -2} and base_exponents("1") == {}
    assert base_exponents("deg") is None and base_exponents("/s") is None and base_exponents("m/s/s") is None
    assert unit_name({"rad": 1, "s": -2}) == "rad/s2" and unit_name({"s": -1}) == "1/s" and unit_name({}) == "1"
    assert [derivative_unit(u) for u in ("rad", "rad/s", "rad.s", "deg")] == ["rad/s", "rad/s2", "rad", "deg/s"]


def _names(flat, units):  # noqa: ANN001, ANN202
    return {name: units.get(sid) for name, sid in flat.outputs.items()}


def test_rc_controller_outputs_get_rad_forwards_and_backwards() -> None:
    """e: the sum of the sampled q [rad]; p: feeds the generator whose q is the
    controller's q_ref [rad] (ZOH and moving averages keep the unit)."""
    flat = rc_controller().flat
    found = infer_signal_units(flat, {})
    assert _names(flat, found.units) == {"tau": "N.m", "e": "rad", "p": "rad"}
    assert found.warnings == []


def _chain():  # noqa: ANN202
    b = DiagramBuilder("chain")
    zoh = b.add(ZeroOrderHold("zoh", 0.1, width=1))
    ma = b.add(MovingAverage("ma", 0.1, derivative_output=True))
    diff = b.add(LagDifference("diff", 0.1, width=1))
    integ = b.add(Integrator("integ", 0.0))
    b.connect(zoh.output("y"), ma.input("u"))
    b.connect(ma.output("y"), diff.input("u"))
    b.connect(ma.output("y"), integ.input("u"))
    b.export_input(zoh.input("u"), "x")
    b.export_output(ma.output("y"), "mean")
    b.export_output(ma.output("dy"), "mean_rate")
    b.export_output(diff.output("y"), "rate")
    b.export_output(integ.output("y"), "area")
    return b.build()


def test_lag_differences_divide_and_integrators_multiply_by_seconds() -> None:
    flat = _chain().flat
    found = infer_signal_units(flat, {"x": Quantity("m")})
    assert _names(flat, found.units) == {"mean": "m", "mean_rate": "m/s", "rate": "m/s", "area": "m.s"}
    # the same from the other end: an output's unit fixes the input's
    back = infer_signal_units(flat, {"rate": Quantity("rad/s")})
    assert back.units[flat.external_inputs["x"].signal] == "rad"


def test_states_of_integrators_and_moving_averages_have_their_outputs_unit() -> None:
    diagram = _chain()
    flat = diagram.flat
    layout = Layout(flat, 4)
    import numpy as np

    variables = build_variables(flat, layout, 3, True, True, [], {"x": Quantity("m")}, np.zeros(layout.nx),
                                np.zeros(layout.n_params))
    units = {v.name: v.unit for v in variables.variables if v.kind in ("state", "derivative")}
    assert units == {"ma.x": "m", "integ.x": "m.s", "der(ma.x)": "m/s", "der(integ.x)": "m"}


def test_disagreeing_declarations_give_no_inferred_unit_and_a_warning() -> None:
    b = DiagramBuilder("mixed")
    add = b.add(Sum("add", "++", width=1))
    zoh = b.add(ZeroOrderHold("zoh", 0.1))
    b.connect(add.output("y"), zoh.input("u"))
    b.export_input(add.input("u0"), "a")
    b.export_input(add.input("u1"), "b")
    b.export_output(zoh.output("y"), "y")
    flat = b.build().flat
    found = infer_signal_units(flat, {"a": Quantity("m"), "b": Quantity("rad")})
    assert found.units.get(flat.outputs["y"]) is None  # not guessed
    assert found.units[flat.external_inputs["a"].signal] == "m"  # the declared ports keep theirs
    assert len(found.warnings) == 1 and "disagree" in found.warnings[0]


def test_a_loop_with_an_implicit_unit_gain_is_not_guessed() -> None:
    """x' = r - x: the sum has x's unit and x's unit times seconds at once."""
    b = DiagramBuilder("lag")
    err = b.add(Sum("err", "+-", width=1))
    integ = b.add(Integrator("integ", 0.0))
    b.connect(err.output("y"), integ.input("u"))
    b.connect(integ.output("y"), err.input("u1"))
    b.export_input(err.input("u0"), "r")
    b.export_output(integ.output("y"), "x")
    flat = b.build().flat
    found = infer_signal_units(flat, {"r": Quantity("m")})
    assert found.units.get(flat.outputs["x"]) is None and found.warnings
    gain = DiagramBuilder("gain")  # a gain breaks the relation: no unit travels through it
    k = gain.add(Gain("k", 2.0, width=1))
    gain.export_input(k.input("u"), "u")
    gain.export_output(k.output("y"), "y")
    flat = gain.build().flat
    assert infer_signal_units(flat, {"u": Quantity("m")}).units.get(flat.outputs["y"]) is None


def test_state_parts_must_add_up(tmp_path) -> None:  # noqa: ANN001
    import numpy as np

    b = DiagramBuilder("bad")
    integ = b.add(Integrator("integ", [0.0, 0.0]))
    integ.quantities = Quantities(state=(StatePart("a", 1),))
    b.export_input(integ.input("u"), "u")
    b.export_output(integ.output("y"), "y")
    flat = b.build().flat
    layout = Layout(flat, 4)
    with pytest.raises(ParameterError, match="do not add up") as info:
        build_variables(flat, layout, 2, True, True, [], {}, np.zeros(2), np.zeros(layout.n_params))
    assert "bad/integ" in str(info.value)


def test_quantities_from_strings_and_mappings() -> None:
    assert as_quantity("rad", "q") == Quantity("rad")
    assert as_quantity({"min": 0.0, "unit": "kg"}, "m") == Quantity("kg", min=0.0)
    with pytest.raises(ParameterError, match="unknown fields of a quantity"):
        as_quantity({"minimum": 0.0}, "m")
    assert Quantity("m", min=0.0).merged(Quantity(max=1.0)) == Quantity("m", min=0.0, max=1.0)
