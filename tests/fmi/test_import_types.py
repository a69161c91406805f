"""Every FMI variable type at the block boundary: numeric ports and parameters, settings, refusals."""

from __future__ import annotations

import zipfile

import fmpy
import numpy as np
import pytest

from blockrc import Constant, DiagramBuilder, simulate
from blockrc.errors import FmuError
from blockrc.fmi.importing import CoSimulationFmu, FmuRunError, fmu_block

VERSIONS = (2, 3)
KINDS = ("cs", "me")
H = 0.1


def types_block(model_fmus, version, kind, **options):
    extra = {"communication_period_s": H} if kind == "cs" else {}
    return fmu_block("plant", model_fmus[f"discrete_types_fmi{version}"], kind, **extra, **options)


def driven(block, **inputs):
    """The block with Constant sources on the named inputs; every numeric output exported."""
    b = DiagramBuilder("types")
    p = b.add(block)
    for port, value in inputs.items():
        c = b.add(Constant(f"src_{port}", value))
        b.connect(c.output("y"), p.input(port))
    for port in p.output_names:
        b.export_output(p.output(port), port)
    return b.build()


def at(result, name, t):
    return np.asarray(result.sample(name, t)).reshape(-1)


@pytest.mark.parametrize("version", VERSIONS)
def test_numeric_variables_of_every_type_are_ports_and_parameters(model_fmus, version):
    block = types_block(model_fmus, version, "cs")
    assert block.input_names == (("count_in", "enable", "mode") + (("level",) if version == 3 else ()))
    assert block.output_names == ("count_out", "active", "next_mode", "label_length") + (
        ("blob_sum",) if version == 3 else ()) + ("value", "steps")
    assert {g.name: g.kind for g in block.input_groups}["mode"] == "enumeration"
    params = block.parameters
    assert float(params["gain"]) == 3.0 and float(params["invert"]) == 0.0 and float(params["offset"]) == 0.5
    assert block.skipped_outputs == ["message"]
    assert block.unsupported_variables == {"command": "String", "message": "String"}


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("version", VERSIONS)
def test_values_pass_through_both_ways(model_fmus, version, kind):
    """Inputs are rounded (Integer, Enumeration) or tested != 0 (Boolean) on the way in;
    outputs come back as floats -- the same values FMPy gives for the same inputs."""
    inputs = {"count_in": 2.4, "enable": 0.3, "mode": 2.0}
    if version == 3:
        inputs["level"] = 7.0
    result = simulate(driven(types_block(model_fmus, version, kind), **inputs), 0.5)
    for t in (0.0, 0.05, 0.3, 0.5):  # from the first instant on (outputs feed through)
        assert at(result, "count_out", t)[0] == 3 * 2 + (7 if version == 3 else 0)
        assert at(result, "active", t)[0] == 1.0
        assert at(result, "next_mode", t)[0] == 3.0
        assert at(result, "value", t)[0] == 0.5 + 2 * 2
        assert at(result, "label_length", t)[0] == 3.0
    if kind == "cs":
        assert at(result, "steps", 0.35)[0] == 3.0  # three steps done by t = 0.3
    names = [("count_in", np.int32), ("enable", np.bool_), ("mode", np.int32)] + ([("level", np.uint8)] if version == 3 else [])
    values = (2, True, 2) + ((7,) if version == 3 else ())
    table = np.array([(0.0, *values), (1.0, *values)], dtype=[("time", float)] + names)
    reference = fmpy.simulate_fmu(str(model_fmus[f"discrete_types_fmi{version}"]), stop_time=0.5, output_interval=H,
                                  input=table, fmi_type="CoSimulation" if kind == "cs" else "ModelExchange")
    for name in ("count_out", "active", "next_mode", "value"):
        assert at(result, name, 0.0)[0] == float(reference[name][0]), name


@pytest.mark.parametrize("version", VERSIONS)
def test_parameters_of_every_type_are_applied(model_fmus, version):
    extra = {"blob": b"\x05\x06"} if version == 3 else {}
    block = types_block(model_fmus, version, "cs", parameters={"gain": 4, "invert": True, "label": "hello", **extra})
    diagram = driven(block, count_in=1.0, enable=1.0, mode=1.0, **({"level": 0.0} if version == 3 else {}))
    result = simulate(diagram, 0.2)
    assert at(result, "count_out", 0.1)[0] == 4.0 and at(result, "active", 0.1)[0] == 0.0  # enable != invert
    assert at(result, "label_length", 0.1)[0] == 5.0
    if version == 3:
        assert at(result, "blob_sum", 0.1)[0] == 11.0
    ctx = diagram.create_context()
    ctx.set_parameter("plant", "gain", -2.0)  # an Integer parameter, tunable per context
    assert at(simulate(diagram, 0.2, context=ctx), "count_out", 0.1)[0] == -2.0


@pytest.mark.parametrize("version", VERSIONS)
def test_a_connected_string_input_is_a_named_error(model_fmus, version):
    block = types_block(model_fmus, version, "cs")
    b = DiagramBuilder("strings")
    p = b.add(block)
    c = b.add(Constant("c", 1.0))
    with pytest.raises(FmuError, match="input 'command' is a String variable") as info:
        b.connect(c.output("y"), p.input("command"))
    assert info.value.context["block"] == "plant" and info.value.context["port"] == "command"
    with pytest.raises(FmuError, match="output 'message' is a String variable"):
        b.export_output("plant.message", "message")
    # unconnected it is no trouble: the input keeps its start value, which start_values may set
    block = types_block(model_fmus, version, "cs", start_values={"command": "go"})
    result = simulate(driven(block, count_in=1.0, enable=0.0, mode=1.0, **({"level": 0.0} if version == 3 else {})), 0.1)
    assert at(result, "count_out", 0.1)[0] == 3.0


def test_out_of_range_integer_input_names_the_variable(model_fmus):
    block = types_block(model_fmus, 3, "cs")
    with pytest.raises(FmuRunError, match="cannot be set into the FMU's UInt8 variable") as info:
        simulate(driven(block, count_in=1.0, enable=0.0, mode=1.0, level=300.0), 0.2)
    ctx = info.value.context
    assert ctx["variable"] == "level" and ctx["found"] == 300.0 and ctx["expected"].startswith("a number in [0, 255]")


def test_an_invalid_enumeration_value_is_the_fmus_error(model_fmus):
    """Enumerations pass as their integer value; the FMU itself refuses a value that is no item."""
    block = types_block(model_fmus, 2, "cs")
    with pytest.raises(FmuRunError, match="fmi2Error from fmi2SetInteger"):
        simulate(driven(block, count_in=1.0, enable=0.0, mode=7.0), 0.2)


def test_a_clock_is_unsupported_only_when_used(model_fmus, tmp_path):
    path = tmp_path / "clocked.fmu"
    clock = ('<Clock name="tick" valueReference="30" causality="input" variability="discrete" '
             'intervalVariability="triggered"/>')
    with zipfile.ZipFile(model_fmus["discrete_types_fmi3"]) as src, zipfile.ZipFile(path, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "modelDescription.xml":
                data = data.replace(b"  </ModelVariables>", clock.encode() + b"\n  </ModelVariables>")
            dst.writestr(item, data)
    block = fmu_block("plant", path, "cs", communication_period_s=H)
    assert isinstance(block, CoSimulationFmu) and block.unsupported_variables["tick"] == "Clock"
    with pytest.raises(FmuError, match="input 'tick' is a Clock variable"):
        block.input("tick")
    with pytest.raises(FmuError, match="cannot set a Clock variable"):
        fmu_block("plant", path, "cs", communication_period_s=H, start_values={"tick": 1.0})
