"""FMU plants in blockrc against ``fmpy.simulate_fmu``: wall time, agreement, and where the time goes.

Rows:

* ``cs_lag`` -- (a) a small Co-Simulation FMU (the tests' two-channel lag,
  ``tests/fmi/fixtures``, built with gcc; FMI 2 and FMI 3) stepped 20 000 times
  at 1 ms with a constant input; FMPy with the same output interval (1 ms).
  Agreement: the outputs at every 10th step of the first 2 s against FMPy's
  (the same FMU on the same steps: they must agree to 1e-12); the largest
  difference over the whole run is reported too (``agreement_full_run``: the arm
  is chaotic, and FMPy's grid ``(n + 1) * h`` differs from the exact ``k / 1000``
  by an ulp at about one point in eight, which the arm amplifies to ~1e-8 by 20 s).
* ``cs_lag_feedthrough`` -- the same with the lag variant whose output ``w``
  feeds through (``w = x + k u``): it is read from the FMU at each hit, after
  the inputs are set, where FMPy reads outputs only after ``doStep``.
* ``cs_arm`` -- the same with the paper's arm FMU (``fmus/arm_cs_fmi2.fmu``,
  ``make -C fmus``; skipped when it is not built), constant torque.
* ``me_lag`` -- (b) the lag's Model Exchange interface over 20 s at rtol 1e-8,
  FMPy with CVode at the same tolerance; agreement against the closed form.
* ``fig2_cs`` -- (c) ``models/fig2_rc.py`` with the Co-Simulation arm FMU at
  1 ms against the native run, over ``--fmu-stop-time`` (default one cycle, 4.5 s);
  ``fmpy_plant_alone_s`` times ``fmpy.simulate_fmu`` stepping the arm alone with
  the torque of that run (an input table, one row per step).

For the CS rows, ``block_alone_s`` is the FMU block without the scheduler: its
update callback called at the 20 000 hits in a plain loop (what the scheduler
calls per step: set the inputs that changed, ``doStep``, read the outputs), to
compare with FMPy's whole loop. For ``cs_lag`` (FMI 2) a cProfile of one blockrc
run splits the time into the FMU block (its update and output callbacks, the
FMI calls under them) and the rest (the scheduler: events, intervals,
recording). Profiling slows both, so the split is reported as fractions.
Results: ``benchmarks/results/fmu.json``.
"""

from __future__ import annotations

import cProfile
import importlib.util
import json
import pstats
import sys
from pathlib import Path
from typing import Any, Callable

import numpy as np

from ..timing import repeat

HELP = "FMU plants vs fmpy.simulate_fmu: CS lag and arm at 1 ms x 20 000, ME lag at 1e-8, Fig. 2 on the CS arm"

ROOT = Path(__file__).resolve().parents[2]
STEP_S = 1e-3
STEPS = 20_000
ROWS = ("cs_lag", "cs_arm", "me_lag", "fig2_cs")


def add_arguments(parser: Any) -> None:
    parser.add_argument("--fmu-rows", nargs="+", choices=ROWS, default=list(ROWS), metavar="ROW",
                        help=f"rows of the fmu suite (default all: {', '.join(ROWS)})")
    parser.add_argument("--fmu-repeats", type=int, default=3, metavar="N", help="timed runs per row (default 3)")
    parser.add_argument("--fmu-stop-time", type=float, default=4.5, metavar="S",
                        help="stop time of the fig2_cs row [s] (default 4.5, one cycle)")


def _lag_fmus() -> dict[str, Path]:
    spec = importlib.util.spec_from_file_location("blockrc_bench_lag_fmus", ROOT / "tests" / "fmi" / "fixtures" / "lag_fmus.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module.build_lag_fmus()


def _open_loop(block: Any, inputs: dict[str, Any]) -> Any:
    from blockrc import Constant, DiagramBuilder

    b = DiagramBuilder("bench")
    p = b.add(block)
    for port, value in inputs.items():
        c = b.add(Constant(f"src_{port}", value))
        b.connect(c.output("y"), p.input(port))
    for port in p.output_names:
        b.export_output(p.output(port), port)
    return b.build()


def _input_table(columns: dict[str, list[float]]) -> np.ndarray:
    """FMPy's input table holding ``{variable: values}`` constant (an FMI 3 array variable: one column of its size)."""
    dtype = [("time", float)] + [(n, float) if len(v) == 1 else (n, float, (len(v),)) for n, v in columns.items()]
    row = tuple(v[0] if len(v) == 1 else tuple(v) for v in columns.values())
    return np.array([(0.0, *row), (1e9, *row)], dtype=dtype)


def _block_seconds(profile: cProfile.Profile) -> tuple[float, float]:
    """(seconds in the FMU block's callbacks, total seconds) of a profile."""
    stats = pstats.Stats(profile)
    block = 0.0
    for (file, _, name), (_, _, _, cumulative, _) in stats.stats.items():  # type: ignore[attr-defined]
        if file.endswith("co_simulation.py") and name in ("_fmu_update", "output"):
            block += cumulative
    return block, stats.total_tt  # type: ignore[attr-defined]


def _row(key: str, name: str, blockrc_run: Callable[[], Any], fmpy_run: Callable[[], Any],
         agreement: Callable[[Any, Any], float], repeats: int, tolerance: float) -> dict[str, Any]:
    blockrc_run(), fmpy_run()  # first-use costs (loading, compiling) are not timed
    ours, theirs = repeat(blockrc_run, repeats), repeat(fmpy_run, repeats)
    error = agreement(ours.result, theirs.result)
    return {"key": key, "name": name, "blockrc_s": ours.median_s, "reference_s": theirs.median_s,
            "ratio": ours.median_s / theirs.median_s, "agreement": error, "agrees": bool(error <= tolerance),
            "tolerance": tolerance, "blockrc_times_s": ours.times_s, "reference_times_s": theirs.times_s}


def cs_rows(path: Path, name: str, key: str, inputs: dict[str, list[float]], repeats: int, profile: bool) -> dict[str, Any]:
    import fmpy

    from blockrc import simulate
    from blockrc.fmi.importing import fmu_block

    stop = STEPS * STEP_S
    diagram = _open_loop(fmu_block("plant", path, "cs", communication_period_s=STEP_S), inputs)
    block = next(b for b in diagram.blocks if b.name == "plant")
    columns: dict[str, list[float]] = {}
    for port, values in inputs.items():
        variables = block.port_variables()[port]
        per = len(values) // len(variables)
        for i, v in enumerate(variables):
            columns[v] = list(values[i * per:(i + 1) * per])
    outputs = [v for port in block.output_names for v in block.port_variables()[port]]

    def ours() -> Any:
        return simulate(diagram, stop)

    def theirs() -> Any:
        return fmpy.simulate_fmu(str(path), stop_time=stop, output_interval=STEP_S, fmi_type="CoSimulation",
                                 input=_input_table(columns), output=outputs)

    def difference(result: Any, reference: Any, steps: range) -> float:
        worst = 0.0
        for k in steps:
            t = reference["time"][k]
            ours_k = np.concatenate([np.asarray(result.sample(port, t)).reshape(-1) for port in block.output_names])
            theirs_k = np.concatenate([np.asarray(reference[v][k], dtype=float).reshape(-1) for v in outputs])
            worst = max(worst, float(np.max(np.abs(ours_k - theirs_k))))
        return worst

    def agreement(result: Any, reference: Any) -> float:
        return difference(result, reference, range(0, 2001, 10))

    def block_alone() -> None:
        from blockrc.framework.block import BlockState

        alone = fmu_block("plant", path, "cs", communication_period_s=STEP_S)
        xd, params, u = alone.initial_discrete_state, alone.parameters, tuple(np.asarray(v) for v in inputs.values())
        update, none = alone.update_callback, np.zeros(0)
        for k in range(STEPS):
            xd = update(k * STEP_S, BlockState(none, xd), u, params)
        alone.close()

    row = _row(key, name, ours, theirs, agreement, repeats, 1e-12)
    row["block_alone_s"] = repeat(block_alone, repeats).median_s
    row["agreement_full_run"] = difference(simulate(diagram, stop), theirs(), range(0, STEPS + 1, 100))
    if profile:
        prof = cProfile.Profile()
        prof.runcall(ours)
        in_block, total = _block_seconds(prof)
        row["profile"] = {"fmu_block_fraction": in_block / total, "scheduler_fraction": 1 - in_block / total,
                          "fmu_block_s_per_step_unprofiled": row["blockrc_s"] * in_block / total / STEPS,
                          "scheduler_s_per_step_unprofiled": row["blockrc_s"] * (1 - in_block / total) / STEPS}
    return row


def me_row(path: Path, repeats: int) -> dict[str, Any]:
    import fmpy

    from blockrc import simulate
    from blockrc.fmi.importing import fmu_block

    stop, rtol = 20.0, 1e-8
    diagram = _open_loop(fmu_block("plant", path, "me"), {"u": [1.0, 1.0]})

    def ours() -> Any:
        return simulate(diagram, stop, rtol=rtol, atol=1e-10)

    def theirs() -> Any:
        return fmpy.simulate_fmu(str(path), stop_time=stop, output_interval=0.01, fmi_type="ModelExchange",
                                 relative_tolerance=rtol, input=_input_table({"u[1]": [1.0], "u[2]": [1.0]}))

    def agreement(result: Any, reference: Any) -> float:
        t = np.linspace(0.0, stop, 201)
        exact = 1 - np.exp(-t[:, None] / np.array([0.5, 2.0]))
        ours_ = np.array([np.asarray(result.sample("y", tk)).reshape(-1) for tk in t])
        theirs_ = np.stack([np.interp(t, reference["time"], reference[f"y[{i}]"]) for i in (1, 2)], axis=1)
        return float(max(np.max(np.abs(ours_ - exact)), np.max(np.abs(theirs_ - exact))))

    return _row("me_lag", "lag ME FMI 2, 20 s, rtol 1e-8 (vs CVode)", ours, theirs, agreement, repeats, 1e-6)


def fig2_row(path: Path, stop: float, repeats: int) -> dict[str, Any]:
    from blockrc import simulate

    spec = importlib.util.spec_from_file_location("bench_fig2_rc", ROOT / "models" / "fig2_rc.py")
    model = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(model)
    with_fmu, native = model.build(plant=path, communication_period_s=STEP_S), model.build()

    def agreement(result: Any, reference: Any) -> float:
        t = np.linspace(0.0, stop, 73)
        return float(max(np.max(np.abs(np.asarray(result.sample("q", tk)) - np.asarray(reference.sample("q", tk))))
                         for tk in t))

    # the CS arm's step error is first order in h (about 0.5 rad/s x h, docs/fmi-import.md): 1e-3 rad at 1 ms
    row = _row("fig2_cs", f"models/fig2_rc.py, CS arm FMU at 1 ms vs native, {stop:g} s",
               lambda: simulate(with_fmu, stop), lambda: simulate(native, stop), agreement, repeats, 1e-3)
    row["fmpy_plant_alone_s"] = _fmpy_arm_alone(path, simulate(with_fmu, stop), stop, repeats)
    return row


def _fmpy_arm_alone(path: Path, result: Any, stop: float, repeats: int) -> float:
    """``fmpy.simulate_fmu`` stepping the arm alone at 1 ms with the torque of the blockrc run
    ``result`` (an input table of one row per step): what any importer pays for the FMU's steps."""
    import fmpy

    t = np.arange(round(stop / STEP_S) + 1) * STEP_S
    tau = result.sample("tau", np.minimum(t, stop))
    table = np.zeros(len(t), dtype=[("time", float), ("tau[1]", float), ("tau[2]", float)])
    table["time"], table["tau[1]"], table["tau[2]"] = t, tau[:, 0], tau[:, 1]

    def alone() -> Any:
        return fmpy.simulate_fmu(str(path), stop_time=stop, output_interval=STEP_S, fmi_type="CoSimulation",
                                 input=table)

    alone()
    return repeat(alone, repeats).median_s


def run(args: Any) -> dict[str, Any]:
    rows = []
    selected = list(args.fmu_rows)
    if "cs_lag" in selected or "me_lag" in selected:
        lags = _lag_fmus()
    if "cs_lag" in selected:
        for version in (2, 3):
            rows.append(cs_rows(lags[f"lag_fmi{version}"], f"lag CS FMI {version}, 20 000 steps of 1 ms", "cs_lag",
                                {"u": [1.0, 1.0]}, args.fmu_repeats, profile=version == 2))
        rows.append(cs_rows(lags["lag_fmi2_feedthrough"], "lag CS FMI 2 with a feedthrough output, 20 000 x 1 ms",
                            "cs_lag_feedthrough", {"u": [1.0, 1.0]}, args.fmu_repeats, profile=False))
    arm = ROOT / "fmus" / "arm_cs_fmi2.fmu"
    if "cs_arm" in selected:
        if arm.is_file():
            rows.append(cs_rows(arm, "arm CS FMI 2, 20 000 steps of 1 ms", "cs_arm", {"tau": [0.5, -0.2]},
                                args.fmu_repeats, profile=False))
        else:
            print("cs_arm: fmus/arm_cs_fmi2.fmu not built (make -C fmus); skipped")
    if "me_lag" in selected:
        rows.append(me_row(lags["lag_fmi2"], args.fmu_repeats))
    if "fig2_cs" in selected:
        if arm.is_file():
            rows.append(fig2_row(arm, args.fmu_stop_time, max(1, min(args.fmu_repeats, 2))))
        else:
            print("fig2_cs: fmus/arm_cs_fmi2.fmu not built (make -C fmus); skipped")
    for row in rows:
        flag = "" if row["agrees"] else "  DISAGREES"
        reference = "native" if row["key"] == "fig2_cs" else "FMPy"
        print(f"{row['name']:<58} blockrc {row['blockrc_s']:8.3f} s  {reference} {row['reference_s']:8.3f} s  "
              f"ratio {row['ratio']:6.1f}  agreement {row['agreement']:.1e} (<= {row['tolerance']:.0e}){flag}"
              + (f", whole run {row['agreement_full_run']:.1e}" if "agreement_full_run" in row else ""))
        if "fmpy_plant_alone_s" in row:
            print(f"    fmpy.simulate_fmu stepping the arm alone with the run's torque: {row['fmpy_plant_alone_s']:.3f} s, "
                  f"{row['fmpy_plant_alone_s'] / row['reference_s']:.1f} x the native run")
        if "block_alone_s" in row:
            print(f"    the FMU block alone (its update at the 20 000 hits, no scheduler): {row['block_alone_s']:.3f} s, "
                  f"{row['block_alone_s'] / row['reference_s']:.2f} x FMPy's whole loop")
        if "profile" in row:
            prof = row["profile"]
            print(f"    cProfile: FMU block {100 * prof['fmu_block_fraction']:.0f} % "
                  f"(~{1e6 * prof['fmu_block_s_per_step_unprofiled']:.1f} us/step), scheduler "
                  f"{100 * prof['scheduler_fraction']:.0f} % (~{1e6 * prof['scheduler_s_per_step_unprofiled']:.1f} us/step)")
    doc = {"rows": rows, "step_s": STEP_S, "steps": STEPS}
    path = args.results_dir / "fmu.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(doc, indent=2) + "\n")
    print(f"wrote {path}")
    return doc
