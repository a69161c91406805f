"""The paper's RC loop (Fig. 2) with the arm imported as an FMU, against the native arm.

Uses the arm FMUs of ``fmus/`` (``make -C fmus``); when they are not built, the
same recipe (``fmus/arm.py``) is exported into a temporary folder first.
"""

from __future__ import annotations

import gc
import importlib.util
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from blockrc import simulate
from blockrc.errors import FmuError
from blockrc.fmi.importing import CoSimulationFmu, ModelExchangeFmu, live_instances
from blockrc.paper.arm_fmu import arm_plant_from_fmu
from blockrc.paper import PaperCase, rc_scheme
from blockrc.paper.loops import initial_arm_state

ROOT = Path(__file__).resolve().parents[2]
NAMES = ["arm_me_fmi2", "arm_me_fmi3", "arm_cs_fmi2", "arm_cs_fmi3"]
TIGHT = {"rtol": 1e-10, "atol": 1e-12}
STOP_S = 1.0


def _load(path: Path):
    spec = importlib.util.spec_from_file_location(f"recipe_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def arm_fmus(tmp_path_factory):
    paths = {n: ROOT / "fmus" / f"{n}.fmu" for n in NAMES}
    missing = [n for n, p in paths.items() if not p.is_file()]
    if missing:
        from blockrc.fmi.export.exporter import export_fmu

        recipe = _load(ROOT / "fmus" / "arm.py")
        out = tmp_path_factory.mktemp("arm_fmus")
        for n in missing:
            _, kind, version = n.split("_")
            paths[n] = out / f"{n}.fmu"
            export_fmu(recipe.build(), paths[n], int(version[-1]), kind, validate=False, **recipe.FMU_EXPORT)
    return paths


@pytest.fixture(scope="module")
def case_and_native():
    case = PaperCase.from_file()
    model = case.plant.with_uncertainty(0.0, 0)
    q0, qd0 = initial_arm_state(case, case.hold_sequence(case.fir_control_points))
    native = simulate(rc_scheme(case, model), STOP_S, **TIGHT)
    return case, model, (q0, qd0), native


def q_at(result, t):
    return np.asarray(result.sample("q", t)).reshape(-1)


def test_arm_plant_has_the_native_ports(arm_fmus):
    for name, path in arm_fmus.items():
        block = arm_plant_from_fmu(path, "arm", (0.3, -0.4), (0.1, 0.2))
        assert isinstance(block, ModelExchangeFmu if "_me_" in name else CoSimulationFmu)
        assert block.input_names == ("tau",) and block.output_names == ("q", "qd")
        assert [p.width for p in block.inputs] == [2] and [p.width for p in block.outputs] == [2, 2]
        assert sorted(block.parameters) == ["J", "d", "g0", "l", "lc", "m"]
        if isinstance(block, ModelExchangeFmu):
            np.testing.assert_array_equal(block.initial_continuous_state, [0.3, -0.4, 0.1, 0.2])
        else:
            np.testing.assert_array_equal(block.initial_discrete_state[1:], [0.3, -0.4, 0.1, 0.2])


def test_wrong_fmu_is_refused(arm_fmus, fmus):
    with pytest.raises(FmuError, match="does not have the arm's ports") as info:
        arm_plant_from_fmu(fmus["lag_fmi2"])
    assert "'u': 2" in info.value.context["found"]


@pytest.mark.parametrize("name", ["arm_me_fmi2", "arm_me_fmi3"])
def test_rc_loop_with_model_exchange_arm_matches_native(arm_fmus, case_and_native, name):
    case, model, (q0, qd0), native = case_and_native
    arm = arm_plant_from_fmu(arm_fmus[name], "arm", q0, qd0)
    result = simulate(rc_scheme(case, model, plant=arm), STOP_S, **TIGHT)
    diff = max(float(np.max(np.abs(q_at(native, t) - q_at(result, t)))) for t in np.linspace(0.0, STOP_S, 101))
    assert diff < 1e-6, diff  # measured: 2.4e-10 rad
    assert np.ptp([q_at(native, t)[0] for t in np.linspace(0, STOP_S, 11)]) > 0.1  # the arm moved


@pytest.mark.parametrize("name", ["arm_cs_fmi2", "arm_cs_fmi3"])
def test_rc_loop_with_co_simulation_arm_within_step_error(arm_fmus, case_and_native, name):
    """The arm FMU sees tau held over each communication step h and the controller
    sees q held: a first-order error, measured ~0.49 rad/s * h in the first second."""
    case, model, (q0, qd0), native = case_and_native
    errors = {}
    for h in ((0.002, 0.001) if name.endswith("fmi2") else (0.002,)):
        arm = arm_plant_from_fmu(arm_fmus[name], "arm", q0, qd0, communication_period_s=h)
        result = simulate(rc_scheme(case, model, plant=arm), STOP_S)
        hits = [k / 100 for k in range(int(STOP_S * 100) + 1)]  # every 10 ms: a hit of both steps
        errors[h] = max(float(np.max(np.abs(q_at(native, t) - q_at(result, t)))) for t in hits)
        assert errors[h] < 0.6 * h, errors  # measured 9.8e-4 rad (2 ms), 4.9e-4 rad (1 ms)
    if len(errors) == 2:
        assert 1.8 < errors[0.002] / errors[0.001] < 2.2, errors  # first order in h
    gc.collect()
    assert live_instances() == 0


def test_fig2_model_takes_an_fmu_plant(arm_fmus, tmp_path):
    """``blockrc simulate models/fig2_rc.py --plant FILE.fmu`` builds the RC loop on the FMU."""
    fig2 = _load(ROOT / "models" / "fig2_rc.py")
    try:
        diagram = fig2.build(plant=str(arm_fmus["arm_cs_fmi2"]))
    except Exception as exc:  # noqa: BLE001
        if "not available in this model yet" in str(exc):
            pytest.skip("models/fig2_rc.py does not take FMU plants yet (see docs/fmi-import.md)")
        raise
    assert any(isinstance(leaf.block, CoSimulationFmu) for leaf in diagram.flat.leaves)
    out = subprocess.run(
        [sys.executable, "-m", "blockrc.cli", "simulate", str(ROOT / "models" / "fig2_rc.py"), "--plant",
         str(arm_fmus["arm_cs_fmi2"]), "--stop-time", "0.05", "--out", str(tmp_path), "--no-progress"],
        capture_output=True, text=True, timeout=300,
    )
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "results.csv").is_file()


def test_source_fmu_is_built_for_this_platform(arm_fmus, tmp_path):
    """An FMU with sources/ but no binary: refused, or built with FMPy's CMake build."""
    import zipfile

    path = tmp_path / "arm_me_fmi2_source_only.fmu"
    with zipfile.ZipFile(arm_fmus["arm_me_fmi2"]) as src, zipfile.ZipFile(path, "w") as dst:
        for item in src.infolist():
            if not item.filename.startswith("binaries/"):
                dst.writestr(item, src.read(item))
    with pytest.raises(FmuError, match="no binary for this platform") as info:
        arm_plant_from_fmu(path)
    assert "build_from_sources=True" in info.value.context["hint"]
    built = arm_plant_from_fmu(path, "arm", (0.1, 0.2), (0.0, 0.0), build_from_sources=True)
    reference = arm_plant_from_fmu(arm_fmus["arm_me_fmi2"], "arm", (0.1, 0.2), (0.0, 0.0))
    with zipfile.ZipFile(path) as zf:
        assert not any(n.startswith("binaries/") for n in zf.namelist())  # the file is unchanged
    from blockrc import Constant, DiagramBuilder

    def hanging(arm):
        b = DiagramBuilder("hanging")
        tau = b.add(Constant("tau", [0.0, 0.0]))
        a = b.add(arm)
        b.connect(tau.output("y"), a.input("tau"))
        b.export_output(a.output("q"), "q")
        return b.build()

    q_built = q_at(simulate(hanging(built), 0.3), 0.3)
    q_ref = q_at(simulate(hanging(reference), 0.3), 0.3)
    np.testing.assert_allclose(q_built, q_ref, atol=1e-12)
    assert abs(q_built[0] - 0.1) > 1e-3  # it fell under gravity
