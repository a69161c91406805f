"""Exported FMUs as other tools see them: symbols, rebuilds, warm starts, derivatives, both interfaces.

Every FMU here is compiled with gcc and run through FMPy (or loaded with ctypes);
see docs/fmi-export.md, "Design: FMUs other tools take without surprises".
"""

from __future__ import annotations

import ctypes
import re
import shutil
import subprocess
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy import instantiate_fmu, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from blockrc.cli.main import main
from blockrc.model_file import load_model
from blockrc.errors import FmuError
from blockrc.fmi.export import export_fmu
from blockrc.fmi.export.build import PLATFORM_FOLDER, fmi_headers_folder
from blockrc.fmi.importing.archive import open_fmu

ROOT = Path(__file__).resolve().parents[2]
CS_NAMES = ["arm_cs_fmi2", "arm_cs_fmi3", "rc_controller_cs_fmi2", "rc_controller_cs_fmi3", "closed_loop_cs_fmi3"]
ALL_NAMES = ["arm_me_fmi2", "arm_me_fmi3", *CS_NAMES]


def _unzip(fmu: Path, folder: Path, keep_binaries: bool = True) -> Path:
    shutil.unpack_archive(str(fmu), str(folder), "zip")
    if not keep_binaries:
        shutil.rmtree(folder / "binaries")
    return folder


def _binary(folder: Path) -> Path:
    (binary,) = (folder / "binaries").rglob("*.so")
    return binary


def _exported_symbols(binary: Path) -> list[str]:
    out = subprocess.run(["nm", "-D", "--defined-only", str(binary)], capture_output=True, text=True, check=True)
    return [line.split()[-1] for line in out.stdout.splitlines() if line.strip()]


def _run(path: Path, **kw: object) -> np.ndarray:
    return fmpy.simulate_fmu(str(path), stop_time=0.5, output_interval=0.05, **kw)


def _same(a: np.ndarray, b: np.ndarray, rtol: float = 1e-12) -> None:
    assert a.dtype.names == b.dtype.names
    for column in a.dtype.names:
        assert np.allclose(a[column], b[column], rtol=rtol, atol=rtol), column


# ------------------------------------------------------------------ symbols
@pytest.mark.parametrize("name", ALL_NAMES)
def test_shipped_binaries_export_only_the_fmi_functions(exported_fmus: dict[str, Path], name: str,
                                                        tmp_path: Path) -> None:
    symbols = _exported_symbols(_binary(_unzip(exported_fmus[name], tmp_path)))
    prefix = f"fmi{name[-1]}"
    assert f"{prefix}Instantiate" in symbols or f"{prefix}InstantiateCoSimulation" in symbols
    assert [s for s in symbols if not s.startswith(prefix)] == []


def test_two_fmus_rebuilt_from_sources_run_side_by_side_in_one_process(
    exported_fmus: dict[str, Path], tmp_path: Path
) -> None:
    """FMPy's CMake (FMI 3) and blockrc's build_from_sources (FMI 2) rebuild binaries that
    export only FMI functions; loaded RTLD_GLOBAL together they do not bind to each other."""
    from fmpy.build import build_platform_binary

    rebuilt, archives = {}, []
    for name in ("arm_cs_fmi3", "closed_loop_cs_fmi3"):  # FMPy's CMake, no -fvisibility flag
        folder = _unzip(exported_fmus[name], tmp_path / name, keep_binaries=False)
        (tmp_path / f"build_{name}").mkdir()
        build_platform_binary(str(folder), build_dir=str(tmp_path / f"build_{name}"))
        rebuilt[name] = folder
    for name in ("arm_cs_fmi2", "rc_controller_cs_fmi2"):  # blockrc's importer, FMU without binaries
        stripped = tmp_path / f"{name}_sources.fmu"
        with zipfile.ZipFile(exported_fmus[name]) as src, zipfile.ZipFile(stripped, "w") as dst:
            for item in src.infolist():
                if not item.filename.startswith("binaries/"):
                    dst.writestr(item, src.read(item))
        archives.append(open_fmu(stripped))  # owns the folder it builds into
        rebuilt[name] = Path(archives[-1].extract_for("cs", build_from_sources=True))
    handles = []
    for name, folder in rebuilt.items():
        binary = _binary(folder)
        assert [s for s in _exported_symbols(binary) if not s.startswith(f"fmi{name[-1]}")] == []
        handles.append(ctypes.CDLL(str(binary), mode=ctypes.RTLD_GLOBAL))
    for name, folder in rebuilt.items():  # every one runs as its shipped original
        _same(_run(folder), _run(exported_fmus[name]), rtol=1e-10)


def _compile_prefixed(folder: Path, version: int, prefix: str, out: Path) -> Path:
    """An object for static linking: no visibility flag, so every global symbol is seen."""
    obj = out / f"{prefix}.o"
    subprocess.run(["gcc", "-std=c99", "-O2", "-fPIC", f"-DFMI{version}_FUNCTION_PREFIX={prefix}",
                    f"-I{folder / 'sources'}",
                    f"-I{fmi_headers_folder()}", "-c", str(folder / "sources" / "fmu.c"), "-o", str(obj)],
                   check=True, capture_output=True)
    return obj


def test_function_prefix_builds_link_into_one_library(exported_fmus: dict[str, Path], tmp_path: Path) -> None:
    """FMI2_FUNCTION_PREFIX / FMI3_FUNCTION_PREFIX: two FMUs' objects link into one library
    (no clashing internal symbol) that exports only the prefixed FMI functions; the FMI 2
    pair is run through ctypes and gives the shipped binaries' results."""
    for version, names in ((2, ("arm_cs_fmi2", "rc_controller_cs_fmi2")), (3, ("arm_cs_fmi3", "closed_loop_cs_fmi3"))):
        objs = [_compile_prefixed(_unzip(exported_fmus[n], tmp_path / n), version, f"{n.split('_')[0]}_", tmp_path)
                for n in names]
        library = tmp_path / f"both_fmi{version}.so"
        subprocess.run(["gcc", "-shared", *map(str, objs), "-o", str(library), "-lm"], check=True)
        symbols = _exported_symbols(library)
        assert symbols and all(re.match(rf"^(arm|rc|closed)_fmi{version}[A-Z]", s) for s in symbols), symbols
        assert {s.split("_fmi")[0] for s in symbols} == {n.split("_")[0] for n in names}
    lib = ctypes.CDLL(str(tmp_path / "both_fmi2.so"))
    for name, prefix in (("arm_cs_fmi2", "arm_"), ("rc_controller_cs_fmi2", "rc_")):
        md = read_model_description(str(exported_fmus[name]))
        outputs = [v for v in md.modelVariables if v.causality == "output"]
        got = _step_through_ctypes(lib, prefix, md.guid, [v.valueReference for v in outputs], 0.05, 10)
        shipped = _run(exported_fmus[name])
        expected = np.column_stack([shipped[v.name] for v in outputs])[1:]
        assert np.allclose(got, expected, rtol=1e-12, atol=1e-12)


def _step_through_ctypes(lib: ctypes.CDLL, prefix: str, guid: str, vrs: list[int], step: float, n: int) -> np.ndarray:
    """A minimal FMI 2 Co-Simulation master on prefixed functions (inputs stay at 0)."""
    from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE

    def fn(name: str, restype: object, *argtypes: object) -> object:
        f = getattr(lib, prefix + name)
        f.restype, f.argtypes = restype, list(argtypes)
        return f

    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(lambda *args: None)
    vp, c_int, c_double = ctypes.c_void_p, ctypes.c_int, ctypes.c_double
    inst = fn("fmi2Instantiate", vp, ctypes.c_char_p, c_int, ctypes.c_char_p, ctypes.c_char_p, vp, c_int, c_int)(
        prefix.encode(), 1, guid.encode(), b"", ctypes.cast(ctypes.byref(callbacks), vp), 0, 0)
    assert inst
    assert fn("fmi2SetupExperiment", c_int, vp, c_int, c_double, c_double, c_int, c_double)(inst, 0, 0.0, 0.0, 0, 0.0) == 0
    assert fn("fmi2EnterInitializationMode", c_int, vp)(inst) == 0
    assert fn("fmi2ExitInitializationMode", c_int, vp)(inst) == 0
    get = fn("fmi2GetReal", c_int, vp, ctypes.POINTER(ctypes.c_uint), ctypes.c_size_t, ctypes.POINTER(c_double))
    do_step = fn("fmi2DoStep", c_int, vp, c_double, c_double, c_int)
    refs, values, rows = (ctypes.c_uint * len(vrs))(*vrs), (c_double * len(vrs))(), []
    for k in range(n):
        assert do_step(inst, k * step, step, 1) == 0
        assert get(inst, refs, len(vrs), values) == 0
        rows.append(list(values))
    fn("fmi2FreeInstance", None, vp)(inst)
    return np.array(rows)


def _documented_build_command() -> str:
    text = (ROOT / "docs" / "fmi-export.md").read_text()
    block = text.split("### Building for another platform", 1)[1].split("```sh", 1)[1].split("```", 1)[0]
    lines = [line.split("#")[0].rstrip() for line in block.strip().splitlines() if not line.startswith("#")]
    return " ".join(line.rstrip("\\").strip() for line in lines)


@pytest.mark.parametrize("name", ["arm_me_fmi2", "rc_controller_cs_fmi3"])
def test_documented_linux_build_command_rebuilds_the_binary(exported_fmus: dict[str, Path], name: str,
                                                            tmp_path: Path) -> None:
    """The exact command of docs/fmi-export.md, and a build of every .c file in sources/."""
    folder = _unzip(exported_fmus[name], tmp_path / name, keep_binaries=False)
    md = read_model_description(str(exported_fmus[name]))
    identifier = (md.coSimulation or md.modelExchange).modelIdentifier
    command = _documented_build_command().replace("MODEL_IDENTIFIER", identifier)
    if md.fmiVersion.startswith("3"):
        command = command.replace("binaries/linux64/", "binaries/x86_64-linux/")
    (folder / "binaries" / PLATFORM_FOLDER[int(md.fmiVersion[0])]).mkdir(parents=True)
    subprocess.run(["bash", "-c", command], cwd=folder, check=True, env={"FMI_HEADERS": str(fmi_headers_folder()),
                                                                       "PATH": "/usr/bin:/bin"})
    assert [s for s in _exported_symbols(_binary(folder)) if not s.startswith("fmi")] == []
    _same(_run(folder), _run(exported_fmus[name]))
    # a build that compiles every .c file it finds works too (the included files are empty alone)
    glob_dir = _unzip(exported_fmus[name], tmp_path / f"{name}_glob")
    binary = _binary(glob_dir)
    binary.unlink()
    sources = sorted(str(p) for p in (glob_dir / "sources").glob("*.c"))
    subprocess.run(["gcc", "-std=c99", "-O2", "-fPIC", "-shared", f"-I{glob_dir / 'sources'}",
                    f"-I{fmi_headers_folder()}", *sources, "-o", str(binary), "-lm"], check=True)
    _same(_run(glob_dir), _run(exported_fmus[name]))


# ------------------------------------------------------------------ warm start
def _cs_instance(path: Path, messages: list[str] | None = None, initialize: bool = True):  # noqa: ANN202
    md = read_model_description(str(path))
    unzipdir = fmpy.extract(str(path))

    def log(*args: object) -> None:
        if messages is not None:
            messages.append(" ".join(a.decode() if isinstance(a, bytes) else str(a) for a in args))

    fmu = instantiate_fmu(unzipdir, md, fmi_type="CoSimulation", logger=log)
    v3 = md.fmiVersion.startswith("3")
    if initialize:
        if v3:
            fmu.enterInitializationMode(startTime=0.0)
        else:
            fmu.setupExperiment(startTime=0.0)
            fmu.enterInitializationMode()
        fmu.exitInitializationMode()
    return fmu, md, v3


def _io(md: object) -> tuple[list[object], list[object]]:
    ins = [v for v in md.modelVariables if v.causality == "input"]
    outs = [v for v in md.modelVariables if v.causality == "output"]
    return ins, outs


def _size(v: object) -> int:
    return int(np.prod(v.shape)) if getattr(v, "shape", None) else 1


def _stepper(fmu: object, md: object, v3: bool):  # noqa: ANN202
    """step(k) sets the staircase inputs at t_k, steps 10 ms and returns the outputs."""
    ins, outs = _io(md)
    n_in, n_out = sum(map(_size, ins)), sum(map(_size, outs))
    in_vrs, out_vrs = [v.valueReference for v in ins], [v.valueReference for v in outs]

    def step(k: int) -> list[float]:
        t = k * 0.01
        if in_vrs:
            values = [0.3 * np.sin(0.9 * (k // 7) + 1.7 * j) for j in range(n_in)]
            (fmu.setFloat64 if v3 else fmu.setReal)(in_vrs, values)
        fmu.doStep(t, 0.01)
        return list(fmu.getFloat64(out_vrs, n_out)) if v3 else list(fmu.getReal(out_vrs))

    return step


@pytest.mark.parametrize("name", CS_NAMES)
def test_state_restored_into_a_fresh_instance_continues_bit_for_bit(exported_fmus: dict[str, Path],
                                                                    name: str) -> None:
    path = exported_fmus[name]
    fmu, md, v3 = _cs_instance(path)
    step = _stepper(fmu, md, v3)
    uninterrupted = [step(k) for k in range(40)]
    fmu.terminate()
    fmu.freeInstance()

    first, md, v3 = _cs_instance(path)
    step = _stepper(first, md, v3)
    before = [step(k) for k in range(17)]
    state = first.getFMUState() if v3 else first.getFMUstate()
    blob = first.serializeFMUState(state) if v3 else first.serializeFMUstate(state)
    (first.freeFMUState if v3 else first.freeFMUstate)(state)
    first.terminate()
    first.freeInstance()

    fresh, md, v3 = _cs_instance(path, initialize=False)  # instantiated only: a warm start
    restored = fresh.deserializeFMUState(blob) if v3 else fresh.deSerializeFMUstate(blob)
    (fresh.setFMUState if v3 else fresh.setFMUstate)(restored)
    step = _stepper(fresh, md, v3)
    after = [step(k) for k in range(17, 40)]
    fresh.terminate()
    fresh.freeInstance()
    assert before + after == uninterrupted  # bit for bit


def test_a_state_of_another_fmu_is_refused_with_a_message(exported_fmus: dict[str, Path]) -> None:
    arm, _, _ = _cs_instance(exported_fmus["arm_cs_fmi2"])
    blob = arm.serializeFMUstate(arm.getFMUstate())
    messages: list[str] = []
    ctl, _, _ = _cs_instance(exported_fmus["rc_controller_cs_fmi2"], messages)
    with pytest.raises(FMICallException):
        ctl.deSerializeFMUstate(blob)
    assert any("fmi2DeSerializeFMUstate: not a serialized state of this FMU" in m for m in messages), messages
    for fmu in (arm, ctl):
        fmu.terminate()
        fmu.freeInstance()


# ------------------------------------------------------------------ directional derivatives
def _me_instance(path: Path, messages: list[str] | None = None):  # noqa: ANN202
    md = read_model_description(str(path))

    def log(*args: object) -> None:
        if messages is not None:
            messages.append(" ".join(a.decode() if isinstance(a, bytes) else str(a) for a in args))

    fmu = instantiate_fmu(fmpy.extract(str(path)), md, fmi_type="ModelExchange", logger=log)
    v3 = md.fmiVersion.startswith("3")
    if v3:
        fmu.enterInitializationMode(startTime=0.0)
        fmu.exitInitializationMode()
        fmu.updateDiscreteStates()
    else:
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        fmu.newDiscreteStates()
    fmu.enterContinuousTimeMode()
    return fmu, md, v3


def _fd_jacobian(set_known, get_unknown, x0: np.ndarray, h: float = 1e-6) -> np.ndarray:  # noqa: ANN001
    """Central differences of the FMU's own values."""
    cols = []
    for j in range(len(x0)):
        step = h * max(1.0, abs(x0[j]))
        up, down = x0.copy(), x0.copy()
        up[j] += step
        down[j] -= step
        set_known(up)
        f_up = np.array(get_unknown())
        set_known(down)
        f_down = np.array(get_unknown())
        cols.append((f_up - f_down) / (2 * step))
    set_known(x0)
    return np.column_stack(cols)


def _assert_close(a: np.ndarray, b: np.ndarray, tol: float = 1e-6) -> None:
    scale = max(1.0, float(np.max(np.abs(b))))
    assert float(np.max(np.abs(a - b))) <= tol * scale, (float(np.max(np.abs(a - b))), scale)


@pytest.mark.parametrize("name", ["arm_me_fmi2", "arm_me_fmi3"])
def test_model_exchange_directional_and_adjoint_derivatives_match_finite_differences(
    exported_fmus: dict[str, Path], name: str
) -> None:
    fmu, md, v3 = _me_instance(exported_fmus[name])
    by_kind = {kind: [v for v in md.modelVariables if v.causality == kind] for kind in ("input", "output")}
    states = [u.variable.derivative for u in md.derivatives]
    derivatives = [u.variable for u in md.derivatives]
    knowns, unknowns = states + by_kind["input"], derivatives + by_kind["output"]
    n_k, n_u = sum(map(_size, knowns)), sum(map(_size, unknowns))
    k_vrs, u_vrs = [v.valueReference for v in knowns], [v.valueReference for v in unknowns]
    x0 = np.array([0.3, -0.7, 1.1, -0.4, 0.8, -1.9])  # q, qd, tau
    get = (lambda vrs, n: list(fmu.getFloat64(vrs, n))) if v3 else (lambda vrs, n: list(fmu.getReal(vrs)))
    put = fmu.setFloat64 if v3 else fmu.setReal
    n_x = sum(map(_size, states))
    fmu.setTime(0.25)

    def set_known(x: np.ndarray) -> None:
        fmu.setContinuousStates((ctypes.c_double * n_x)(*x[:n_x]), n_x)
        put([v.valueReference for v in by_kind["input"]], list(x[n_x:]))

    set_known(x0)
    fd = _fd_jacobian(set_known, lambda: get(u_vrs, n_u), x0)
    if v3:
        jac = np.column_stack([fmu.getDirectionalDerivative(u_vrs, k_vrs, list(e), n_u) for e in np.eye(n_k)])
        adjoint = np.vstack([fmu.getAdjointDerivative(u_vrs, k_vrs, list(e), n_k) for e in np.eye(n_u)])
        _assert_close(adjoint, fd)  # rows of J^T e_i = rows of J
    else:
        jac = np.column_stack([fmu.getDirectionalDerivative(u_vrs, k_vrs, list(e)) for e in np.eye(n_k)])
    _assert_close(jac, fd)
    assert np.max(np.abs(fd)) > 1.0  # a real Jacobian, not zeros
    fmu.terminate()
    fmu.freeInstance()


@pytest.mark.parametrize("name", ["rc_controller_cs_fmi2", "rc_controller_cs_fmi3"])
def test_co_simulation_output_derivatives_with_respect_to_inputs(exported_fmus: dict[str, Path], name: str) -> None:
    """d tau / d(q, qd) of the RC controller after a few steps (its held part fixed)."""
    fmu, md, v3 = _cs_instance(exported_fmus[name])
    step = _stepper(fmu, md, v3)
    for k in range(12):
        step(k)
    ins, outs = _io(md)
    tau = [v for v in outs if v.name.startswith("tau")]
    n_in, n_tau = sum(map(_size, ins)), sum(map(_size, tau))
    in_vrs, tau_vrs = [v.valueReference for v in ins], [v.valueReference for v in tau]
    put = fmu.setFloat64 if v3 else fmu.setReal
    x0 = np.array([0.2, -0.1, 0.5, 0.3])
    put(in_vrs, list(x0))
    fd = _fd_jacobian(lambda x: put(in_vrs, list(x)),
                      lambda: fmu.getFloat64(tau_vrs, n_tau) if v3 else fmu.getReal(tau_vrs), x0)
    if v3:
        jac = np.column_stack([fmu.getDirectionalDerivative(tau_vrs, in_vrs, list(e), n_tau) for e in np.eye(n_in)])
    else:
        jac = np.column_stack([fmu.getDirectionalDerivative(tau_vrs, in_vrs, list(e)) for e in np.eye(n_in)])
    _assert_close(jac, fd)
    assert np.max(np.abs(fd)) > 1.0
    fmu.terminate()
    fmu.freeInstance()


def test_a_parameter_as_known_is_refused_by_name(exported_fmus: dict[str, Path]) -> None:
    messages: list[str] = []
    fmu, md, _ = _me_instance(exported_fmus["arm_me_fmi2"], messages)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    with pytest.raises(FMICallException):
        fmu.getDirectionalDerivative([vr["q[1]"]], [vr["J[1]"]], [1.0])
    assert any("fmi2GetDirectionalDerivative: J[1] cannot be a known" in m for m in messages), messages
    fmu.freeInstance()


# ------------------------------------------------------------------ both interfaces
@pytest.mark.parametrize("version", [2, 3])
def test_one_fmu_with_both_interfaces_validates_and_runs_either_way(version: int, tmp_path: Path) -> None:
    path = tmp_path / f"arm_both_fmi{version}.fmu"
    if version == 3:  # through the command line, checked both ways before it is written
        assert main(["export", str(ROOT / "fmus" / "arm.py"), "--fmi-version", "3", "--fmi-type", "both",
                     "-o", str(path)]) == 0
    else:
        recipe = load_model(ROOT / "fmus" / "arm.py")
        report = export_fmu(recipe.build({}), path, 2, "both", **recipe.module.FMU_EXPORT)
        assert report.interfaces == ("me", "cs")
        assert report.checks["me_max_scaled_error"] <= 1e-8 and report.checks["cs_max_scaled_error"] <= 1e-7
        assert report.checks["cs_state_restore"] == "exact"
    md = read_model_description(str(path))
    assert md.modelExchange.modelIdentifier == md.coSimulation.modelIdentifier
    assert validate_fmu(str(path)) == []
    proc = subprocess.run([shutil.which("fmutool") or "fmutool", "-input", str(path), "-check"],
                          capture_output=True, text=True)
    assert proc.returncode == 0 and "No semantic error" in proc.stdout + proc.stderr, proc.stdout + proc.stderr
    me = fmpy.simulate_fmu(str(path), fmi_type="ModelExchange", stop_time=1.0, output_interval=0.05,
                           relative_tolerance=1e-12)
    cs = fmpy.simulate_fmu(str(path), fmi_type="CoSimulation", stop_time=1.0, output_interval=0.05)
    q = "q" if version == 3 else "q[1]"
    assert np.max(np.abs(np.asarray(me[q]) - np.asarray(cs[q]))) < 1e-8
    assert np.max(np.abs(np.asarray(me[q]) - np.asarray(me[q])[0])) > 1e-2  # the arm falls


def test_both_interfaces_refuse_delayed_reads(tmp_path: Path) -> None:
    recipe = load_model(ROOT / "fmus" / "rc_controller.py")
    with pytest.raises(FmuError, match="Model Exchange cannot carry delayed reads"):
        export_fmu(recipe.build({}), tmp_path / "x.fmu", 3, "both", validate=False)


# ------------------------------------------------------------------ the model description
@pytest.mark.parametrize("name", ALL_NAMES)
def test_every_variable_has_a_unit_and_fmi3_uses_arrays(exported_fmus: dict[str, Path], name: str) -> None:
    md = read_model_description(str(exported_fmus[name]))
    assert [v.name for v in md.modelVariables if not v.unit] == []
    assert {c.name for c in md.logCategories} == {"logEvents", "logStatusWarning", "logStatusError"}
    if name.endswith("fmi3"):
        assert not [v.name for v in md.modelVariables if "[" in v.name]
        widths = {v.name: v.shape for v in md.modelVariables}
        assert {k: widths[k] for k in ("q", "qd")} == {"q": (2,), "qd": (2,)} if "arm" in name else True


def test_controller_outputs_get_units_along_the_wires(exported_fmus: dict[str, Path]) -> None:
    md = read_model_description(str(exported_fmus["rc_controller_cs_fmi3"]))
    units = {v.name: (v.unit, v.shape) for v in md.modelVariables}
    assert units["e"] == ("rad", (2,)) and units["p"] == ("rad", (2,))
    assert units["tau"] == ("N.m", (2,)) and units["q"] == ("rad", (2,)) and units["qd"] == ("rad/s", (2,))


def test_states_and_derivatives_are_named_described_and_in_units(exported_fmus: dict[str, Path]) -> None:
    md = read_model_description(str(exported_fmus["arm_me_fmi2"]))
    v = {x.name: x for x in md.modelVariables}
    assert (v["arm.q[1]"].unit, v["arm.qd[2]"].unit) == ("rad", "rad/s")
    assert (v["der(arm.q[1])"].unit, v["der(arm.qd[1])"].unit) == ("rad/s", "rad/s2")
    assert "joint angles" in v["arm.q[1]"].description and "arm_model/arm" in v["arm.q[1]"].description
    assert [u.variable.derivative.name for u in md.derivatives] == ["arm.q[1]", "arm.q[2]", "arm.qd[1]", "arm.qd[2]"]
    assert float(v["J[1]"].min) == 0.0 and v["g0"].min is None
    md3 = read_model_description(str(exported_fmus["arm_me_fmi3"]))
    assert [(u.variable.name, u.variable.derivative.name, u.variable.shape) for u in md3.derivatives] == [
        ("der(arm.q)", "arm.q", (2,)), ("der(arm.qd)", "arm.qd", (2,))]


@pytest.mark.parametrize("name", ["arm_cs_fmi2", "arm_cs_fmi3"])
def test_negative_inertia_is_refused_with_a_logged_message(exported_fmus: dict[str, Path], name: str) -> None:
    messages: list[str] = []
    fmu, md, v3 = _cs_instance(exported_fmus[name], messages)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    if v3:
        with pytest.raises(FMICallException):
            fmu.setFloat64([vr["J"]], [-0.5, 0.0115])
        assert fmu.getFloat64([vr["J"]], 2) == [0.0115, 0.0115]  # nothing of J applied
        expected = "fmi3SetFloat64: J = -0.5 is below its minimum 0"
    else:
        with pytest.raises(FMICallException):
            fmu.setReal([vr["J[1]"]], [-0.5])
        assert fmu.getReal([vr["J[1]"]]) == [0.0115]
        expected = "fmi2SetReal: J[1] = -0.5 is below its minimum 0"
    assert any(expected in m for m in messages), messages
    fmu.freeInstance()


def test_unknown_log_category_is_refused(exported_fmus: dict[str, Path]) -> None:
    messages: list[str] = []
    fmu, _, _ = _cs_instance(exported_fmus["arm_cs_fmi2"], messages)
    with pytest.raises(FMICallException):
        fmu.setDebugLogging(True, ["logEverything"])
    assert any("unknown log category logEverything" in m for m in messages), messages
    fmu.setDebugLogging(True, ["logEvents"])
    fmu.freeInstance()


def test_quantities_override_bounds_and_nominals(tmp_path: Path) -> None:
    recipe = load_model(ROOT / "fmus" / "arm.py")
    path = tmp_path / "arm_nominal.fmu"
    export_fmu(recipe.build({}), path, 2, "me", validate=False,
               quantities={"arm.q": {"nominal": 0.5}, "tau": {"max": 10.0, "min": -10.0}},
               **recipe.module.FMU_EXPORT)
    md = read_model_description(str(path))
    v = {x.name: x for x in md.modelVariables}
    assert float(v["arm.q[1]"].nominal) == 0.5 and float(v["tau[2]"].max) == 10.0
    messages: list[str] = []
    fmu, md, _ = _me_instance(path, messages)
    nominals = (ctypes.c_double * 4)()
    fmu.getNominalsOfContinuousStates(nominals, 4)
    assert list(nominals) == [0.5, 0.5, 1.0, 1.0]
    with pytest.raises(FMICallException):
        fmu.setReal([v["tau[1]"].valueReference], [11.0])
    assert any("tau[1] = 11 is above its maximum 10" in m for m in messages), messages
    fmu.freeInstance()


def test_an_interface_the_fmu_does_not_declare_is_refused(exported_fmus: dict[str, Path]) -> None:
    from fmpy.fmi2 import FMU2Model

    messages: list[str] = []
    md = read_model_description(str(exported_fmus["arm_cs_fmi2"]))
    fmu = FMU2Model(guid=md.guid, unzipDirectory=fmpy.extract(str(exported_fmus["arm_cs_fmi2"])),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="arm")
    from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
    from fmpy.logging import addLoggerProxy

    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(lambda env, name, status, cat, msg: messages.append(msg.decode()))
    addLoggerProxy(ctypes.byref(callbacks))
    with pytest.raises(Exception, match="Failed to instantiate"):
        fmu.instantiate(callbacks=callbacks)
    assert any("fmi2Instantiate: this FMU provides no Model Exchange interface" in m for m in messages), messages


def test_a_matrix_parameter_is_a_row_major_fmi3_array_and_column_major_fmi2_scalars(tmp_path: Path) -> None:
    from blockrc import DiagramBuilder, Gain

    K = np.array([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]])
    b = DiagramBuilder("matrix")
    gain = b.add(Gain("k", K))
    b.export_input(gain.input("u"), "u")
    b.export_output(gain.output("y"), "y")
    diagram = b.build()
    u = [0.5, -1.0, 2.0]
    for version in (2, 3):
        path = tmp_path / f"matrix_fmi{version}.fmu"
        export_fmu(diagram, path, version, "cs", parameters=["k.K"], validate=False)
        md = read_model_description(str(path))
        params = [v for v in md.modelVariables if v.causality == "parameter"]
        if version == 3:
            (k,) = params
            assert k.name == "K" and k.shape == (2, 3)
            assert [float(x) for x in k.start.split()] == list(K.reshape(-1))  # row-major
        else:
            assert [v.name for v in params] == ["K[1,1]", "K[2,1]", "K[1,2]", "K[2,2]", "K[1,3]", "K[2,3]"]
        fmu, md, v3 = _cs_instance(path, initialize=False)
        vr = {v.name: v.valueReference for v in md.modelVariables}
        K2 = K * np.array([[1.0], [10.0]])  # set a new matrix, then y = K2 u
        if v3:
            fmu.setFloat64([vr["K"]], list(K2.reshape(-1)))
        else:
            fmu.setReal([vr[f"K[{i + 1},{j + 1}]"] for j in range(3) for i in range(2)], list(K2.T.reshape(-1)))
        if v3:
            fmu.enterInitializationMode(startTime=0.0)
            fmu.exitInitializationMode()
            fmu.setFloat64([vr["u"]], u)
            y = fmu.getFloat64([vr["y"]], 2)
        else:
            fmu.setupExperiment(startTime=0.0)
            fmu.enterInitializationMode()
            fmu.exitInitializationMode()
            fmu.setReal([vr[f"u[{i}]"] for i in (1, 2, 3)], u)
            y = fmu.getReal([vr["y[1]"], vr["y[2]"]])
        assert np.allclose(y, K2 @ u, rtol=1e-15)
        fmu.freeInstance()
