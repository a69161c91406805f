"""Can CasADi run a Model Exchange FMU on a compiled path? ``python -m benchmarks.casadi_fmu``.

For each FMU -- the tests' fixtures (``tests/fmi/fixtures``, built with gcc) and
the paper's arm FMUs (``fmus/``, ``make -C fmus``; skipped when not built) -- this
script tries ``casadi.DaeBuilder(name, fmu_path)`` and
``DaeBuilder.create(..., ["x", "u", "p"], ["ode"])`` (a ``casadi.Function`` that
calls the FMU's C API from C++), and reports:

* what CasADi finds (states, inputs, parameters, outputs) or why it refuses;
* whether the right-hand side equals FMPy's ``getDerivatives`` at a state other
  than the start state (CasADi must set the state of a standard-conforming FMU
  with ``fmi2SetContinuousStates``);
* whether the Jacobian (``Function.jacobian``) is available and its sparsity;
* for FMUs without events: a CVODES integration over 20 s at rtol 1e-8 through
  ``casadi.integrator`` (no Python per step) against ``fmpy.simulate_fmu``
  (CVode, same tolerance), both timed, and both against each other.

The findings are written up in ``docs/fmi-import.md`` ("Model Exchange on a
compiled path"). Results: ``benchmarks/results/casadi_fmu.json``.
"""

from __future__ import annotations

import importlib.util
import json
import sys
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
STOP_S, RTOL, ATOL = 20.0, 1e-8, 1e-10


def _fixture_fmus() -> dict[str, Path]:
    paths: dict[str, Path] = {}
    for stem, builder in (("lag_fmus", "build_lag_fmus"), ("model_fmus", "build_model_fmus")):
        spec = importlib.util.spec_from_file_location(f"blockrc_bench_{stem}", ROOT / "tests" / "fmi" / "fixtures" / f"{stem}.py")
        module = importlib.util.module_from_spec(spec)
        sys.modules[spec.name] = module
        spec.loader.exec_module(module)
        paths.update(getattr(module, builder)())
    return paths


def candidates() -> dict[str, Path]:
    fixtures = _fixture_fmus()
    names = ["lag_fmi2", "lag_fmi3", "feedthrough_fmi2", "feedthrough_fmi3", "bouncing_ball_fmi2",
             "bouncing_ball_fmi3", "stair_fmi2", "discrete_types_fmi2"]
    out = {n: fixtures[n] for n in names}
    for n in ("arm_me_fmi2", "arm_me_fmi3"):
        if (ROOT / "fmus" / f"{n}.fmu").is_file():
            out[n] = ROOT / "fmus" / f"{n}.fmu"
    return out


def _fmpy_derivatives(path: Path, x: np.ndarray, u: dict[str, float]) -> np.ndarray:
    """FMPy: instantiate, initialise, set the inputs and ``x``, ``getDerivatives``."""
    import fmpy
    from fmpy.fmi2 import FMU2Model
    from fmpy.fmi3 import FMU3Model

    md = fmpy.read_model_description(str(path))
    unzip = fmpy.extract(str(path))
    v2 = md.fmiVersion == "2.0"
    cls = FMU2Model if v2 else FMU3Model
    fmu = cls(guid=md.guid if v2 else md.instantiationToken, unzipDirectory=unzip,
              modelIdentifier=md.modelExchange.modelIdentifier, instanceName="probe")
    fmu.instantiate()
    if v2:
        fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    if v2:
        fmu.newDiscreteStates()
    else:
        fmu.updateDiscreteStates()
    fmu.enterContinuousTimeMode()
    by_name = {v.name: v for v in md.modelVariables}
    for name, value in u.items():
        (fmu.setReal if v2 else fmu.setFloat64)([by_name[name].valueReference], [value])
    fmu.setContinuousStates((len(x) * __import__("ctypes").c_double)(*x), len(x))
    dx = (len(x) * __import__("ctypes").c_double)()
    (fmu.getDerivatives if v2 else fmu.getContinuousStateDerivatives)(dx, len(x))
    fmu.terminate()
    fmu.freeInstance()
    return np.array(dx)


def probe(name: str, path: Path) -> dict[str, Any]:
    import casadi as ca
    import fmpy

    row: dict[str, Any] = {"fmu": name}
    t0 = time.perf_counter()
    try:
        dae = ca.DaeBuilder(name.replace("_", ""), str(path))
    except RuntimeError as exc:
        row["refused"] = str(exc).strip().splitlines()[-1][:200]
        return row
    row["load_s"] = time.perf_counter() - t0
    row["x"], row["u"], row["p"], row["y"] = dae.x(), dae.u(), dae.p(), dae.y()
    md = fmpy.read_model_description(str(path))
    row["fmu_inputs"] = [v.name for v in md.modelVariables if v.causality == "input"]
    row["fmu_event_indicators"] = int(md.numberOfEventIndicators or 0)
    try:
        f = dae.create("f", ["x", "u", "p"], ["ode"])
    except RuntimeError as exc:
        row["refused"] = "create: " + str(exc).strip().splitlines()[-1][:200]
        return row
    nx, nu = f.size1_in(0), f.size1_in(1)
    row["nx"], row["nu"] = nx, nu
    p0 = np.array([float(dae.get(n)) for n in dae.p()]) if dae.p() else np.zeros(0)
    x = np.linspace(0.3, -0.2, nx) if nx else np.zeros(0)  # not the start state
    u = np.full(nu, 0.5)
    try:
        ours = np.asarray(f(x, u, p0)).reshape(-1)
    except RuntimeError as exc:
        row["refused"] = "evaluate: " + str(exc).strip().splitlines()[-1][:200]
        return row
    if nx:
        reference = _fmpy_derivatives(path, x, dict(zip(dae.u(), u)))
        row["rhs_error_vs_fmpy"] = float(np.max(np.abs(ours - reference)))
    try:
        jac = f.jacobian()
        row["jacobian_nnz_dx"] = int(jac.sparsity_out(0).nnz())
    except RuntimeError as exc:
        row["jacobian"] = str(exc).strip().splitlines()[-1][:200]
    if nx and not row["fmu_event_indicators"] and row.get("rhs_error_vs_fmpy", 1.0) < 1e-9:
        row.update(_integrate(dae, f, path, p0, nx, nu))
    return row


def _integrate(dae: Any, f: Any, path: Path, p0: np.ndarray, nx: int, nu: int) -> dict[str, Any]:
    import casadi as ca
    import fmpy

    x, pu = ca.MX.sym("x", nx), ca.MX.sym("pu", nu + p0.size)
    grid = np.linspace(0.0, STOP_S, 2001)
    integrator = ca.integrator("I", "cvodes", {"x": x, "p": pu, "ode": f(x, pu[:nu], pu[nu:])}, 0.0, grid[1:].tolist(),
                               {"reltol": RTOL, "abstol": ATOL})
    x0 = np.array([float(dae.get(n)) for n in dae.x()])
    args = {"x0": x0, "p": np.concatenate([np.full(nu, 1.0), p0])}
    integrator(**args)
    t0 = time.perf_counter()
    xs = np.asarray(integrator(**args)["xf"])
    casadi_s = time.perf_counter() - t0
    table = np.array([(0.0, *[1.0] * nu), (1e9, *[1.0] * nu)], dtype=[("time", float)] + [(n, float) for n in dae.u()])
    kwargs = dict(stop_time=STOP_S, output_interval=0.01, fmi_type="ModelExchange", relative_tolerance=RTOL,
                  input=table if nu else None, output=dae.x())
    fmpy.simulate_fmu(str(path), **kwargs)
    t0 = time.perf_counter()
    ref = fmpy.simulate_fmu(str(path), **kwargs)
    fmpy_s = time.perf_counter() - t0
    theirs = np.stack([np.interp(grid[1:], ref["time"], ref[n]) for n in dae.x()])
    return {"cvodes_s": casadi_s, "fmpy_s": fmpy_s, "stats": {k: v for k, v in integrator.stats().items()
                                                              if k in ("nfevals", "nsteps", "njevals")},
            "max_difference_vs_fmpy": float(np.max(np.abs(xs - theirs)))}


def main() -> int:
    warnings.simplefilter("ignore")
    rows = [probe(n, p) for n, p in candidates().items()]
    for row in rows:
        print(json.dumps(row))
    out = ROOT / "benchmarks" / "results" / "casadi_fmu.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"rows": rows, "stop_s": STOP_S, "rtol": RTOL}, indent=2) + "\n")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
