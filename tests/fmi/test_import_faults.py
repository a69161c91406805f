"""FMU failures during a run: a named FmuError, the instance freed, partial results kept."""

from __future__ import annotations

import gc

import numpy as np
import pytest

from blockrc import Constant, DiagramBuilder, simulate
from blockrc.errors import FmuError, SimulationError
from blockrc.fmi.importing import FmuRunError, fmu_block, live_instances



T_FAULT = 0.2
H = 0.01
CASES = {  # fault -> (parameters, message, status label)
    "error": ({"fail_time": T_FAULT}, "returned fmi{v}Error from", "fmi{v}Error (3)"),
    "fatal": ({"fail_time": T_FAULT, "fail_status": 4}, "returned fmi{v}Fatal from", "fmi{v}Fatal (4)"),
    "nan": ({"nan_time": T_FAULT}, "returned a non-finite", "fmi{v}OK with NaN/inf values"),
}
FUNCTIONS = {  # (version, kind, fault) -> FMI function named in the error
    (2, "me", "error"): "fmi2GetDerivatives", (2, "me", "nan"): "fmi2GetDerivatives",
    (3, "me", "error"): "fmi3GetContinuousStateDerivatives", (3, "me", "nan"): "fmi3GetContinuousStateDerivatives",
    (2, "cs", "error"): "fmi2DoStep", (2, "cs", "nan"): "fmi2GetReal",
    (3, "cs", "error"): "fmi3DoStep", (3, "cs", "nan"): "fmi3GetFloat64",
}


def run(path, kind, parameters):
    extra = {"communication_period_s": H} if kind == "cs" else {}
    b = DiagramBuilder("faulty")
    c = b.add(Constant("u", [1.0, 1.0]))
    p = b.add(fmu_block("plant", path, kind, parameters=parameters, **extra))
    b.connect(c.output("y"), p.input("u"))
    b.export_output(p.output("y"), "y")
    return simulate(b.build(), 0.4, max_interval_s=0.05)


@pytest.mark.parametrize("fault", sorted(CASES))
@pytest.mark.parametrize("kind", ["me", "cs"])
@pytest.mark.parametrize("version", [2, 3])
def test_fault_is_named_freed_and_keeps_partial_results(fmus, version, kind, fault):
    parameters, message, status = CASES[fault]
    with pytest.raises(FmuError, match=message.format(v=version)) as info:
        run(fmus[f"lag_fmi{version}"], kind, parameters)
    err = info.value
    assert isinstance(err, FmuRunError) and isinstance(err, SimulationError)
    ctx = err.context
    assert ctx["block"] == "faulty/plant"  # the full block path
    assert ctx["fmu"] == f"lag_fmi{version}.fmu"
    assert ctx["status"] == status.format(v=version)
    assert ctx["function"] == FUNCTIONS[(version, kind, "nan" if fault == "nan" else "error")]
    # the simulation time of the failure: within one step/interval of the injected time
    assert T_FAULT - H - 1e-12 <= float(ctx["time"]) <= T_FAULT + 0.05, ctx["time"]
    if fault != "nan":
        assert "injected failure" in ctx["log"]  # the FMU's own log message is kept
    # the results up to the failure come with the error
    partial = err.partial_result
    assert partial is not None and len(partial.time) > 0
    assert T_FAULT - 0.05 - 1e-9 <= partial.time[-1] <= T_FAULT
    # the last recorded value: ME the state there, CS the output held from the hit before
    t_value = partial.time[-1] if kind == "me" else partial.time[-1] - H
    expected = 1 - np.exp(-t_value / np.array([0.5, 2.0]))
    np.testing.assert_allclose(np.asarray(partial.sample("y", partial.time[-1])).reshape(-1), expected, atol=1e-6)
    gc.collect()
    assert live_instances() == 0  # freed (fatal: abandoned, no further FMI call)


def test_error_message_reads_well(fmus):
    with pytest.raises(FmuError) as info:
        run(fmus["lag_fmi2"], "cs", {"fail_time": T_FAULT})
    text = str(info.value)
    for part in ("the FMU returned fmi2Error from fmi2DoStep", "block: faulty/plant", "fmu: lag_fmi2.fmu", "status: fmi2Error (3)",
                 "time: 0.19", "step: doStep from 0.19 s to 0.2 s", "instance was freed"):
        assert part in text, text


# ------------------------------------------------------------ the culprit is named
@pytest.mark.parametrize("version, kind", [(2, "me"), (2, "cs"), (3, "me"), (3, "cs")])
def test_failed_instantiation_keeps_the_fmus_own_log(fmus, version, kind):
    name = "lag_fmi2_wrong_guid" if version == 2 else "lag_fmi3_wrong_token"
    with pytest.raises(FmuError, match="could not be instantiated") as info:
        run(fmus[name], kind, {})
    ctx = info.value.context
    wrong = "wrong GUID" if version == 2 else "wrong instantiation token"
    assert wrong in ctx["log"] and "5eff}" in ctx["log"] and "[Error]" in ctx["log"]
    assert ctx["fmu"] == f"{name}.fmu" and ctx["function"].startswith(f"fmi{version}Instantiate")
    assert f"log: [Error] {wrong}" in str(info.value)
    gc.collect()
    assert live_instances() == 0


# ------------------------------------------------------------ values that are not numbers
@pytest.mark.parametrize(
    "options, parameter",
    [
        ({"start_values": {"x": "abc"}}, "x"),
        ({"start_values": {"x[1]": "abc"}}, "x[1]"),
        ({"start_values": {"x": [1.0, None]}}, "x"),
        ({"start_values": {"u": {"a": 1}}}, "u"),
        ({"parameters": {"T": "abc"}}, "T"),
        ({"parameters": {"T[2]": "abc"}}, "T[2]"),
        ({"parameters": {"k": float("nan")}}, "k"),
        ({"parameters": {"fail_status": "three"}}, "fail_status"),
        ({"start_values": [("x", 1.0)]}, "start_values"),
        ({"parameters": "T=1"}, "parameters"),
    ],
)
@pytest.mark.parametrize("kind", ["me", "cs"])
def test_a_value_that_is_not_a_number_is_a_parameter_error(fmus, kind, options, parameter):
    from blockrc.errors import ParameterError

    extra = {"communication_period_s": H} if kind == "cs" else {}
    with pytest.raises(ParameterError) as info:
        fmu_block("arm", fmus["lag_fmi2"], kind, **options, **extra)
    ctx = info.value.context
    assert (ctx["block"], ctx["fmu"], ctx["parameter"]) == ("arm", "lag_fmi2.fmu", parameter)
    assert str(info.value).startswith(("an FMU parameter or start value must be", "parameters must map",
                                       "start_values must map"))


@pytest.mark.parametrize("period", ["soon", 0, -0.1, 10**400])
def test_a_bad_communication_period_names_the_block(fmus, period):
    from blockrc.errors import SampleTimeError

    with pytest.raises(SampleTimeError) as info:
        fmu_block("arm", fmus["lag_fmi2"], "cs", communication_period_s=period)
    assert info.value.context["block"] == "arm" and list(info.value.context)[0] == "block"
