"""Exported FMUs, compiled with gcc and run through FMPy, against blockrc itself."""

from __future__ import annotations

import ctypes
import shutil
import subprocess
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy import extract, instantiate_fmu, read_model_description
from fmpy.validation import validate_fmu

from blockrc.blocks import TransportDelay
from blockrc.cli.main import main
from blockrc.model_file import load_model
from blockrc.errors import FmuError, ParameterError
from blockrc.fmi.export import export_fmu
from blockrc.fmi.export.validation import ValidationSpec, validate_export
from blockrc.framework.diagram import DiagramBuilder
from blockrc.paper.case import PaperCase
from blockrc.paper.runs import run_case
from blockrc.simulation.options import SimulationOptions
from blockrc.systems import steady_state_signal

CASE = PaperCase.from_file()

FMU_RECIPES = Path(__file__).resolve().parents[2] / "fmus"

#: The seven FMUs of fmus/ (built once per session by the conftest fixture ``exported_fmus``).
EXPORT_NAMES = ["arm_me_fmi2", "arm_cs_fmi2", "arm_me_fmi3", "arm_cs_fmi3", "rc_controller_cs_fmi2",
                "rc_controller_cs_fmi3", "closed_loop_cs_fmi3"]


def recipe(name: str):  # noqa: ANN201 - the loaded model file
    """The model file of an export."""
    return load_model(FMU_RECIPES / f"{name.split('_me_')[0].split('_cs_')[0]}.py")


@pytest.fixture(scope="module")
def native_rc_errors() -> np.ndarray:
    run, _ = run_case(PaperCase.from_file(), "rc", 0.0, 0)
    return np.array(run.metrics.via_error_per_cycle)


@pytest.mark.parametrize("name", EXPORT_NAMES)
def test_fmpy_validate_and_fmu_manipulation_toolbox_are_clean(exported_fmus: dict[str, Path], name: str) -> None:
    path = exported_fmus[name]
    assert validate_fmu(str(path)) == []
    proc = subprocess.run([shutil.which("fmutool") or "fmutool", "-input", str(path), "-check"],
                          capture_output=True, text=True)
    text = proc.stdout + proc.stderr
    assert proc.returncode == 0, text
    assert "No semantic error" in text and "does not validate" not in text


@pytest.mark.parametrize("name", ["arm_me_fmi2", "arm_me_fmi3", "arm_cs_fmi2", "arm_cs_fmi3"])
def test_arm_fmu_matches_native_arm_under_the_same_torque(exported_fmus: dict[str, Path], name: str) -> None:
    model = recipe(name)
    kind, version = name.split("_")[1], int(name[-1])
    spec = ValidationSpec(stop_time_s=2.0, step_size_s=0.01, me_tolerance=1e-8, cs_tolerance=1e-8)
    checks = validate_export(exported_fmus[name], model.build({}), version, kind, spec, SimulationOptions())
    assert checks["fmpy_validate"] == "no problems"
    assert checks["max_scaled_error"] <= 1e-8
    if kind == "cs":
        assert checks["state_restore"] == "exact"


def test_arm_parameters_are_tunable_with_units(exported_fmus: dict[str, Path]) -> None:
    md = read_model_description(str(exported_fmus["arm_cs_fmi3"]))
    params = {v.name: v for v in md.modelVariables if v.causality == "parameter"}
    assert set(params) == {"J", "d", "m", "lc", "l", "g0"}  # FMI 3 arrays
    assert all(v.variability == "tunable" for v in params.values())
    assert params["J"].shape == (2,) and params["g0"].shape == ()
    assert params["J"].unit == "kg.m2" and params["g0"].unit == "m/s2"
    # no gravity: the arm at rest stays at rest; with gravity it falls
    rest = fmpy.simulate_fmu(str(exported_fmus["arm_cs_fmi3"]), stop_time=0.5, output_interval=0.1,
                             start_values={"g0": 0.0})
    fall = fmpy.simulate_fmu(str(exported_fmus["arm_cs_fmi3"]), stop_time=0.5, output_interval=0.1)
    assert np.allclose(rest["q"][:, 0], 0.1, atol=1e-12)
    assert abs(fall["q"][-1, 0] - 0.1) > 1e-2


def test_model_structure_lists_real_dependencies(exported_fmus: dict[str, Path]) -> None:
    md = read_model_description(str(exported_fmus["rc_controller_cs_fmi2"]))
    deps = {u.variable.name: sorted(d.name for d in (u.dependencies or [])) for u in md.outputs}
    assert deps["tau[1]"] == ["q[1]", "q[2]", "qd[1]", "qd[2]"]  # the PD law feeds q, qd through
    assert deps["e[1]"] == [] and deps["p[1]"] == []  # held: no direct feedthrough
    arm = read_model_description(str(exported_fmus["arm_me_fmi2"]))
    der = {u.variable.name: sorted(d.name for d in (u.dependencies or [])) for u in arm.derivatives}
    assert der["der(arm.q[1])"] == ["arm.qd[1]"]  # q1' = qd1 only
    assert "tau[1]" in der["der(arm.qd[1])"]
    arm3 = read_model_description(str(exported_fmus["arm_me_fmi3"]))  # arrays: whole-array dependencies
    der3 = {u.variable.name: sorted(d.name for d in (u.dependencies or [])) for u in arm3.derivatives}
    assert der3 == {"der(arm.q)": ["arm.qd"], "der(arm.qd)": ["arm.q", "arm.qd", "tau"]}


def _master(
    arm_path: Path, ctl_path: Path, step: float, with_derivatives: bool, cycles: int = CASE.cycles
) -> np.ndarray:
    """Gauss-Seidel co-simulation of the RC controller FMU around the arm FMU.

    Every step: read q, qd from the arm (no feedthrough), give them to the
    controller (with their time derivatives, FMI 2 input derivatives), read tau
    (and d tau / dt), give it to the arm, step both. Returns q at every knot.
    """
    fmus = []
    for path in (arm_path, ctl_path):
        md = read_model_description(str(path))
        fmu = instantiate_fmu(extract(str(path)), md, fmi_type="CoSimulation")
        v3 = md.fmiVersion.startswith("3")
        # element name -> value reference (FMI 3 arrays: by the array's name)
        table = {v.name: v.valueReference for v in md.modelVariables}
        fmus.append((fmu, table, v3))
    (arm, avr, v3), (ctl, cvr, _) = fmus
    hold = CASE.hold_sequence(CASE.fir_control_points)
    T = CASE.knot_span_s
    x0 = [*steady_state_signal(hold, CASE.degree, 0, T)(0.0), *steady_state_signal(hold, CASE.degree, 1, T)(0.0)]
    for fmu in (arm, ctl):
        if v3:
            fmu.enterInitializationMode(startTime=0.0)
        else:
            fmu.setupExperiment(startTime=0.0)
            fmu.enterInitializationMode()
    set_real = (lambda f: f.setFloat64) if v3 else (lambda f: f.setReal)
    if v3:
        set_real(arm)([avr["arm.q"], avr["arm.qd"]], x0)
    else:
        set_real(arm)([avr[n] for n in ("arm.q[1]", "arm.q[2]", "arm.qd[1]", "arm.qd[2]")], x0)
    for fmu in (arm, ctl):
        fmu.exitInitializationMode()
    names = ["q", "qd"] if v3 else ["q[1]", "q[2]", "qd[1]", "qd[2]"]
    tau_names = ["tau"] if v3 else ["tau[1]", "tau[2]"]

    def vrs(table: dict[str, int], keys: list[str]) -> ctypes.Array:
        return (ctypes.c_uint32 * len(keys))(*[table[k] for k in keys])

    a_out, c_in = vrs(avr, names), vrs(cvr, names)
    a_tau, c_tau = vrs(avr, tau_names), vrs(cvr, tau_names)
    nq, nt = len(names), len(tau_names)
    y, dy = (ctypes.c_double * 4)(), (ctypes.c_double * 4)()
    tau, dtau = (ctypes.c_double * 2)(), (ctypes.c_double * 2)()
    one4, one2 = (ctypes.c_int32 * 4)(1, 1, 1, 1), (ctypes.c_int32 * 2)(1, 1)
    if v3:
        get_a = lambda: arm.fmi3GetFloat64(arm.component, a_out, nq, y, 4)  # noqa: E731
        put_c = lambda: ctl.fmi3SetFloat64(ctl.component, c_in, nq, y, 4)  # noqa: E731
        get_c = lambda: ctl.fmi3GetFloat64(ctl.component, c_tau, nt, tau, 2)  # noqa: E731
        put_a = lambda: arm.fmi3SetFloat64(arm.component, a_tau, nt, tau, 2)  # noqa: E731
        step_both = lambda t: (ctl.doStep(t, step), arm.doStep(t, step))  # noqa: E731
    else:
        get_a = lambda: arm.fmi2GetReal(arm.component, a_out, 4, y)  # noqa: E731
        put_c = lambda: ctl.fmi2SetReal(ctl.component, c_in, 4, y)  # noqa: E731
        get_c = lambda: ctl.fmi2GetReal(ctl.component, c_tau, 2, tau)  # noqa: E731
        put_a = lambda: arm.fmi2SetReal(arm.component, a_tau, 2, tau)  # noqa: E731
        step_both = lambda t: (ctl.fmi2DoStep(ctl.component, t, step, 1),  # noqa: E731
                               arm.fmi2DoStep(arm.component, t, step, 1))
    n = int(round(cycles * CASE.period_s / step))
    per_knot = int(round(T / step))
    knots = []
    for k in range(n + 1):
        t = k * step
        get_a()
        if k % per_knot == 0:
            knots.append([y[0], y[1]])
        if k == n:
            break
        put_c()
        if with_derivatives:
            arm.fmi2GetRealOutputDerivatives(arm.component, a_out, 4, one4, dy)
            ctl.fmi2SetRealInputDerivatives(ctl.component, c_in, 4, one4, dy)
        get_c()
        put_a()
        if with_derivatives:
            ctl.fmi2GetRealOutputDerivatives(ctl.component, c_tau, 2, one2, dtau)
            arm.fmi2SetRealInputDerivatives(arm.component, a_tau, 2, one2, dtau)
        step_both(t)
    for fmu in (arm, ctl):
        fmu.terminate()
        fmu.freeInstance()
    q = np.array(knots)
    N = CASE.n_points
    return np.array([np.max(np.abs(CASE.via_points.T - q[c * N:(c + 1) * N])) for c in range(cycles)])


def test_rc_controller_fmu_around_arm_fmu_gives_the_paper_via_point_errors(
    exported_fmus: dict[str, Path], native_rc_errors: np.ndarray
) -> None:
    """FMI 2 with first-order input/output derivatives: coupling error O(h^2)."""
    errors = _master(exported_fmus["arm_cs_fmi2"], exported_fmus["rc_controller_cs_fmi2"], 1e-3, True)
    assert native_rc_errors[-1] < 1e-7 < native_rc_errors[0]  # the learning works natively
    assert np.max(np.abs(errors - native_rc_errors)) < 1e-6


def _rc_loop_with_sampled_torque(step: float):  # noqa: ANN202 - a Diagram
    """blockrc's Fig. 2 loop with the torque sampled and held every ``step`` seconds:
    exactly what a co-simulation with inputs held over each step computes."""
    from blockrc.blocks import ZeroOrderHold
    from blockrc.robots.blocks import InverseDynamicsController, TwoLinkArm
    from blockrc.systems import bspline_generator
    from blockrc.systems.repetitive_control import repetitive_control

    hold = CASE.hold_sequence(CASE.fir_control_points)
    T = CASE.knot_span_s
    b = DiagramBuilder("arm_loop")
    gen = b.add(bspline_generator("generator", CASE.degree, T, 2, hold, max_derivative=2))
    ctrl = b.add(InverseDynamicsController("controller", CASE.plant.with_uncertainty(0.0, 0), "pd"))
    arm = b.add(TwoLinkArm("arm", CASE.plant, steady_state_signal(hold, CASE.degree, 0, T)(0.0),
                           steady_state_signal(hold, CASE.degree, 1, T)(0.0)))
    zoh = b.add(ZeroOrderHold("communication", step, width=2))
    for port in ("q", "qd", "qdd"):
        b.connect(gen.output(port), ctrl.input(f"{port}_ref"))
    b.connect(arm.output("q"), ctrl.input("q"))
    b.connect(arm.output("qd"), ctrl.input("qd"))
    b.connect(ctrl.output("tau"), zoh.input("u"))
    b.connect(zoh.output("y"), arm.input("tau"))
    b.export_input(gen.input("p"), "p")
    b.export_output(arm.output("q"), "q")
    return repetitive_control("rc_sampled", b.build(), CASE.via_points, T, CASE.degree, CASE.fir_r, kp=CASE.kp,
                              enable_at_s=(CASE.rc_on_cycle - 1) * CASE.period_s)


def test_fmi3_pair_equals_blockrc_with_the_torque_held_per_step(exported_fmus: dict[str, Path]) -> None:
    """FMI 3 CS has no input derivatives: inputs are held over a communication step,
    an O(h) coupling error; blockrc with the same sample-and-hold gives the same run."""
    from blockrc.paper.metrics import measure
    from blockrc.simulation import simulate

    step, cycles = 2e-2, 6  # learning is on from cycle 5
    errors = _master(exported_fmus["arm_cs_fmi3"], exported_fmus["rc_controller_cs_fmi3"], step, False, cycles)
    sampled = simulate(_rc_loop_with_sampled_torque(step), cycles * CASE.period_s)
    reference = np.array(measure(sampled, CASE.with_(cycles=cycles)).via_error_per_cycle)
    assert reference[-1] < 0.1 * reference[0]  # the learning acts within the run
    assert np.max(np.abs(errors - reference)) < 1e-6


def test_closed_loop_fmu_gives_the_paper_via_point_errors(
    exported_fmus: dict[str, Path], native_rc_errors: np.ndarray
) -> None:
    """The whole loop in one FMU, stepped once per knot span (doStep lands on the ticks)."""
    path = exported_fmus["closed_loop_cs_fmi3"]
    T = CASE.knot_span_s
    res = fmpy.simulate_fmu(str(path), stop_time=CASE.cycles * CASE.period_s, output_interval=T, output=["q"])
    q = np.asarray(res["q"])  # an FMI 3 array of 2
    N = CASE.n_points
    errors = np.array([np.max(np.abs(CASE.via_points.T - q[c * N:(c + 1) * N])) for c in range(CASE.cycles)])
    assert np.max(np.abs(errors - native_rc_errors)) < 1e-8


def test_model_exchange_refuses_delayed_reads(tmp_path: Path) -> None:
    b = DiagramBuilder("delayed")
    d = b.add(TransportDelay("lag", 0.1, width=1))
    b.export_input(d.input("u"), "u")
    b.export_output(d.output("y"), "y")
    with pytest.raises(FmuError, match="Model Exchange cannot carry delayed reads") as info:
        export_fmu(b.build(), tmp_path / "x.fmu", 2, "me")
    assert "delayed/lag" in str(info.value) and "fmi_type='cs'" in str(info.value)
    assert not (tmp_path / "x.fmu").exists()


def test_bad_arguments_are_named(tmp_path: Path) -> None:
    diagram = recipe("arm_me_fmi2").build({})
    with pytest.raises(ParameterError, match="must end in .fmu"):
        export_fmu(diagram, tmp_path / "arm.zip")
    with pytest.raises(ParameterError, match="unsupported FMI version"):
        export_fmu(diagram, tmp_path / "arm.fmu", fmi_version=1)
    with pytest.raises(ParameterError, match="no such parameter") as info:
        export_fmu(diagram, tmp_path / "arm.fmu", parameters=["arm.mass"])
    assert "arm_model/arm" in str(info.value)


def test_source_fmu_rebuilds_with_fmpy_from_its_own_build_description(
    exported_fmus: dict[str, Path], tmp_path: Path
) -> None:
    """sources/ is complete: FMPy's CMake build (its own FMI headers, the FMI 3
    buildDescription.xml) gives a binary that runs exactly like blockrc's."""
    from fmpy.build import build_platform_binary

    name = "arm_cs_fmi3"
    unzipdir = tmp_path / name
    shutil.unpack_archive(str(exported_fmus[name]), str(unzipdir), "zip")
    shutil.rmtree(unzipdir / "binaries")
    build = tmp_path / "build"
    build.mkdir()
    build_platform_binary(str(unzipdir), build_dir=str(build))
    rebuilt = fmpy.simulate_fmu(str(unzipdir), stop_time=1.0, output_interval=0.05)
    original = fmpy.simulate_fmu(str(exported_fmus[name]), stop_time=1.0, output_interval=0.05)
    for column in original.dtype.names:
        assert np.allclose(rebuilt[column], original[column], rtol=1e-12, atol=1e-12), column


@pytest.mark.parametrize("name", ["arm_me_fmi2", "rc_controller_cs_fmi2"])
def test_fmi2_model_description_lists_the_one_translation_unit(exported_fmus: dict[str, Path], name: str) -> None:
    import zipfile

    md = read_model_description(str(exported_fmus[name]))
    listed = {f for config in md.buildConfigurations for fs in config.sourceFileSets for f in fs.sourceFiles}
    with zipfile.ZipFile(exported_fmus[name]) as archive:
        shipped = {n.split("/", 1)[1] for n in archive.namelist() if n.startswith("sources/") and n.endswith(".c")}
        unity = archive.read("sources/fmu.c").decode()
    assert listed == {"fmu.c"}
    assert shipped == {"fmu.c", "brc_solver.c", "brc_engine.c", "brc_access.c", "brc_fmi.c", "fmi2_functions.c",
                       "model.c", "model_equations.c"}
    assert all(f'#include "{name}"' in unity for name in shipped - {"fmu.c"})


def test_a_non_finite_derivative_ends_the_step_with_a_named_error(exported_fmus: dict[str, Path]) -> None:
    messages: list[str] = []

    def logger(*args: object) -> None:
        messages.append(" ".join(a.decode() if isinstance(a, bytes) else str(a) for a in args))

    with pytest.raises(Exception, match="fmi2DoStep"):  # g0 has no bounds: NaN is accepted, then fails
        fmpy.simulate_fmu(str(exported_fmus["arm_cs_fmi2"]), stop_time=0.1, output_interval=0.01,
                          start_values={"g0": float("nan")}, logger=logger)
    assert any("fmi2DoStep: the state derivative became NaN or infinite (t = 0 s)" in m for m in messages), messages


def test_rk4_option_and_multirate_model_exchange_with_time_events(tmp_path: Path) -> None:
    """Fixed-step RK4 co-simulation of the arm; the multirate demo (two periodic
    rates, no delays) as Model Exchange with time events: both checked on export."""
    from blockrc.fmi.export import SolverSettings

    arm = recipe("arm_cs_fmi2")
    report = export_fmu(arm.build({}), tmp_path / "arm_rk4.fmu", 2, "cs",
                        solver=SolverSettings("rk4", fixed_step_s=1e-3),
                        validation=ValidationSpec(stop_time_s=1.0, step_size_s=0.01, cs_tolerance=1e-8),
                        **{k: v for k, v in arm.module.FMU_EXPORT.items() if k not in ("stop_time_s", "step_size_s")})
    assert report.checks["max_scaled_error"] <= 1e-8
    md = read_model_description(str(tmp_path / "arm_rk4.fmu"))
    assert md.coSimulation.maxOutputDerivativeOrder == 1 and md.coSimulation.canInterpolateInputs
    demo = load_model(Path(__file__).resolve().parents[2] / "models" / "demo_multirate.py")
    report = export_fmu(demo.build({}), tmp_path / "demo_me.fmu", 3, "me", stop_time_s=1.0, step_size_s=0.01)
    assert report.rate_sets == 3  # control alone, monitor alone, both (at 0.3 s, 0.8 s, ...)
    assert report.checks["max_scaled_error"] <= 1e-8


def test_command_line_reports_an_impossible_export(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["export", str(FMU_RECIPES / "rc_controller.py"), "--fmi-type", "me", "-o", str(tmp_path / "x.fmu")])
    assert code == 2
    err = capsys.readouterr().err
    assert "Model Exchange cannot carry delayed reads" in err and "rc_controller/generator" in err


def test_non_symbolic_blocks_are_refused_by_name(tmp_path: Path) -> None:
    from blockrc.blocks import PythonFunction

    b = DiagramBuilder("mixed")
    f = b.add(PythonFunction("square", lambda t, u: u * u))
    b.export_input(f.input("u"), "u")
    b.export_output(f.output("y"), "y")
    with pytest.raises(FmuError, match="only symbolic blocks can be exported") as info:
        export_fmu(b.build(), tmp_path / "mixed.fmu", 3, "cs")
    assert "mixed/square" in str(info.value)


def test_model_exchange_state_round_trip(exported_fmus: dict[str, Path]) -> None:
    """fmi2GetFMUstate / fmi2SetFMUstate / serialization on a Model Exchange instance."""
    path = exported_fmus["arm_me_fmi2"]
    md = read_model_description(str(path))
    fmu = instantiate_fmu(extract(str(path)), md, fmi_type="ModelExchange")
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    fmu.newDiscreteStates()
    fmu.enterContinuousTimeMode()
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu.setTime(0.25)
    x = (ctypes.c_double * 4)(0.3, -0.1, 1.0, 2.0)
    fmu.setContinuousStates(x, 4)
    before = fmu.getReal([vr["qd[1]"], vr["der(arm.qd[1])"]])
    blob = fmu.serializeFMUstate(fmu.getFMUstate())
    fmu.setTime(1.0)
    fmu.setContinuousStates((ctypes.c_double * 4)(0.0, 0.0, 0.0, 0.0), 4)
    assert fmu.getReal([vr["qd[1]"]]) == [0.0]
    fmu.setFMUstate(fmu.deSerializeFMUstate(blob))
    assert fmu.getReal([vr["qd[1]"], vr["der(arm.qd[1])"]]) == before == [1.0, before[1]]
    fmu.terminate()
    fmu.freeInstance()


def test_an_output_path_that_cannot_be_the_fmu_is_refused_before_export(tmp_path: Path) -> None:
    diagram = recipe("arm_me_fmi2").build({})
    folder = tmp_path / "out.fmu"
    folder.mkdir()
    with pytest.raises(ParameterError, match="the output file is a directory") as info:
        export_fmu(diagram, folder)
    assert info.value.context["found"] == str(folder) and str(folder / "out.fmu") in info.value.context["hint"]
    assert list(folder.iterdir()) == []  # nothing written into it
    plain = tmp_path / "notes.txt"
    plain.write_text("a file\n")
    with pytest.raises(ParameterError, match="folder is a regular file") as info:
        export_fmu(diagram, plain / "sub" / "arm.fmu")
    assert str(plain) in info.value.context["expected"]
    for bad in (3.0, b"arm.fmu", None, ["arm.fmu"]):
        with pytest.raises(ParameterError, match="the output file must be a path"):
            export_fmu(diagram, bad)


@pytest.mark.parametrize("argument, value", [
    ("fmi_version", "2"), ("fmi_version", True), ("fmi_version", np.array([2, 3])), ("fmi_type", ["me"]),
    ("parameters", "arm.J"), ("parameters", [1]), ("units", ["N.m"]), ("units", {"tau": 1}), ("solver", "rk4"),
    ("options", {"nodes": 5}), ("output_derivatives", "yes"), ("description", 7), ("stop_time_s", -1.0),
    ("stop_time_s", float("nan")), ("step_size_s", 0), ("step_size_s", "0.01"), ("validate", 1), ("validation", 1.0),
    ("model_name", ""), ("model_name", 3),
])
def test_a_bad_argument_is_named_before_anything_is_generated(tmp_path: Path, argument: str, value: object) -> None:
    diagram = recipe("arm_me_fmi2").build({})
    with pytest.raises(ParameterError) as info:
        export_fmu(diagram, tmp_path / "arm.fmu", **{argument: value})
    assert info.value.context["parameter"] == argument
    assert not (tmp_path / "arm.fmu").exists()
