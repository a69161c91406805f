"""Opening FMUs: load-time faults, ports and parameters from the model description."""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np
import pytest

from blockrc.errors import FmuError
from blockrc.fmi.importing import CoSimulationFmu, ModelExchangeFmu, fmu_block, live_instances, open_fmu
from blockrc.fmi.importing.variables import group_variables



# ---------------------------------------------------------------- load-time faults
def test_not_a_zip_is_named(fmus):
    with pytest.raises(FmuError, match="not a zip archive") as info:
        open_fmu(fmus["not_a_zip"])
    assert info.value.context["fmu"] == "not_a_zip.fmu"
    assert "this is a text" in info.value.context["found"]


def test_missing_file(tmp_path):
    with pytest.raises(FmuError, match="FMU file not found"):
        open_fmu(tmp_path / "nothing.fmu")


def test_no_binary_for_this_platform(fmus):
    with pytest.raises(FmuError, match="no binary for this platform") as info:
        fmu_block("plant", fmus["no_binary"], "me")
    assert info.value.context["expected"] == "binaries/linux64/lag.so"
    assert "win64" in info.value.context["found"]


@pytest.mark.parametrize("version", ["1.0", "4.0"])
def test_unsupported_fmi_version(fmus, tmp_path, version):
    path = fmus["fmi1"]
    if version != "1.0":
        path = tmp_path / "fmi4.fmu"
        with zipfile.ZipFile(fmus["lag_fmi2"]) as src, zipfile.ZipFile(path, "w") as dst:
            for item in src.infolist():
                data = src.read(item)
                if item.filename == "modelDescription.xml":
                    data = data.replace(b'fmiVersion="2.0"', b'fmiVersion="4.0"')
                dst.writestr(item, data)
    with pytest.raises(FmuError, match="unsupported FMI version") as info:
        open_fmu(path)
    assert info.value.context["found"] == repr(version)
    assert info.value.context["expected"] == "2.0 or 3.x"


def test_zip_slip_is_refused_before_extraction(fmus):
    escaped = Path(fmus["zip_slip"]).parent.parent / "escaped.txt"
    with pytest.raises(FmuError, match="path that escapes its folder") as info:
        fmu_block("plant", fmus["zip_slip"], "cs", communication_period_s=0.1)
    assert "../../escaped.txt" in info.value.context["found"]
    assert not escaped.exists()


@pytest.mark.parametrize("member", ["/etc/evil", "a\\b.txt", "C:/x.txt", "resources/../../x"])
def test_other_escaping_paths(tmp_path, fmus, member):
    path = tmp_path / "bad.fmu"
    with zipfile.ZipFile(fmus["lag_fmi2"]) as src, zipfile.ZipFile(path, "w") as dst:
        for item in src.infolist():
            dst.writestr(item, src.read(item))
        dst.writestr(member, b"x")
    with pytest.raises(FmuError, match="escapes its folder"):
        open_fmu(path)


def test_symlink_member_is_refused(tmp_path, fmus):
    path = tmp_path / "link.fmu"
    with zipfile.ZipFile(fmus["lag_fmi2"]) as src, zipfile.ZipFile(path, "w") as dst:
        for item in src.infolist():
            dst.writestr(item, src.read(item))
        link = zipfile.ZipInfo("resources/link")
        link.external_attr = (0o120777 << 16)
        dst.writestr(link, "/etc/passwd")
    with pytest.raises(FmuError, match="symbolic link"):
        open_fmu(path)


def test_missing_interface(tmp_path, fmus):
    path = tmp_path / "me_only.fmu"
    with zipfile.ZipFile(fmus["lag_fmi2"]) as src, zipfile.ZipFile(path, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "modelDescription.xml":
                data = data.replace(b'<CoSimulation modelIdentifier="lag" canHandleVariableCommunicationStepSize="true" canNotUseMemoryManagementFunctions="true"/>', b"")
            dst.writestr(item, data)
    assert open_fmu(path).kinds == ("me",)
    with pytest.raises(FmuError, match="does not implement Co-Simulation"):
        fmu_block("plant", path, "cs", communication_period_s=0.1)
    assert isinstance(fmu_block("plant", path), ModelExchangeFmu)


# ---------------------------------------------------------------- ports and parameters
@pytest.mark.parametrize("name", ["lag_fmi2", "lag_fmi3"])
def test_ports_and_parameters_from_the_model_description(fmus, name):
    block = fmu_block("plant", fmus[name], "me")
    assert block.input_names == ("u",) and block.output_names == ("y",)
    assert block.inputs[0].width == 2 and block.outputs[0].width == 2
    assert block.outputs[0].depends_on == ()  # y depends on the states only
    params = block.parameters
    assert sorted(params) == ["T", "fail_status", "fail_time", "k", "nan_time"]  # the Integer one too
    np.testing.assert_array_equal(params["T"], [0.5, 2.0])
    assert float(params["fail_status"]) == 3.0
    assert float(params["k"]) == 1.0
    assert block.n_states == 2
    expected = {"lag_fmi2": ["u[1]", "u[2]"], "lag_fmi3": ["u"]}[name]
    assert block.port_variables()["u"] == expected
    assert live_instances() == 0  # the probe instance was freed


def test_default_interface_is_co_simulation(fmus):
    block = fmu_block("plant", fmus["lag_fmi2"])
    assert isinstance(block, CoSimulationFmu)
    assert block.period == pytest.approx(0.01)  # the DefaultExperiment stepSize


def test_port_map_overrides_grouping(fmus):
    block = fmu_block("plant", fmus["lag_fmi2"], "me", port_map={"u_fast": "u[1]", "u_slow": "u[2]", "y_all": ["y[2]", "y[1]"]})
    assert block.input_names == ("u_fast", "u_slow")
    assert block.output_names == ("y_all",)
    assert block.port_variables()["y_all"] == ["y[2]", "y[1]"]


def test_port_map_with_unknown_variable(fmus):
    with pytest.raises(FmuError, match="port map names variables"):
        fmu_block("plant", fmus["lag_fmi2"], "me", port_map={"v": ["u[1]", "nope"]})


def test_unknown_parameter_and_start_value(fmus):
    with pytest.raises(FmuError, match="no such parameter") as info:
        fmu_block("plant", fmus["lag_fmi2"], "me", parameters={"tau": 1.0})
    assert "T" in info.value.context["expected"]
    with pytest.raises(FmuError, match="no such variable"):
        fmu_block("plant", fmus["lag_fmi2"], "me", start_values={"q": 1.0})
    with pytest.raises(FmuError, match="wrong size"):
        fmu_block("plant", fmus["lag_fmi2"], "me", parameters={"T": [1.0, 2.0, 3.0]})


def test_incomplete_array_is_reported():
    class V:
        def __init__(self, name):
            self.name, self.shape, self.valueReference = name, (), 0

    with pytest.raises(FmuError, match="complete array"):
        group_variables([V("q[1]"), V("q[3]")], "x.fmu", "output")
    groups = group_variables([V("a.b"), V("q[2]"), V("q[1]")], "x.fmu", "output")
    assert [(g.name, g.width, g.variable_names) for g in groups] == [("a_b", 1, ["a.b"]), ("q", 2, ["q[1]", "q[2]"])]


def test_state_events_and_time_events_become_witnesses_and_time_events(fmus):
    from blockrc import DiagramBuilder, simulate

    for name in ("lag_fmi2_events", "lag_fmi3_events"):
        block = fmu_block("plant", fmus[name], "me")
        assert [w.name for w in block.witnesses] == ["event_indicators"]
        fmu_block("plant", fmus[name], "cs", communication_period_s=0.1)  # Co-Simulation as before
    block = fmu_block("plant", fmus["lag_fmi2_time_event"], "me")
    b = DiagramBuilder("timed")
    b.add(block)
    for port in block.input_names:
        b.export_input(block.input(port), port)
    d = b.build()
    ctx = d.create_context()
    for port in block.input_names:
        ctx.fix_input(port, np.zeros(d.flat.external_inputs[port].width))
    r = simulate(d, 1.0, context=ctx)
    assert 0.7 in [float(e) for e in r.events if e.kind == "time"]
    assert live_instances() == 0
