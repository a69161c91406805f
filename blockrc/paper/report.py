"""report.md of ``blockrc paper``: the tables, the acceptance checks, the figures.

:func:`summary_table` is also what the command prints at the end.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any, Sequence

import numpy as np

from ..simulation import SimulationOptions
from .case import PaperCase

if TYPE_CHECKING:  # pragma: no cover
    from .reproduce import PaperResults

#: Figure roles, captions (in the paper's words) in report order.
FIGURE_CAPTIONS = {
    "fig5": "Fig. 5. Reference trajectory q*(t) and joint positions q(t), integral (a) and repetitive (b) control, "
            "uncertainty ±10 %.",
    "fig6": "Fig. 6. Tracking error, integral (a) and repetitive (b) control, uncertainty ±10 %.",
    "fig7": "Fig. 7. Tracking error with RC during the 10th cycle, uncertainty ±10 % (a) and ±50 % (b); circles: "
            "the via-points.",
    "fig8": "Fig. 8. Tracking error, integral (a) and repetitive (b) control, uncertainty ±50 %.",
    "fig9": "Fig. 9. Maximum error (10th cycle, max over the draws) over the uncertainty γ and the knot span T, "
            "integral (a) and repetitive (b) control.",
    "convergence": "Via-point error of every RC run per cycle: constant while the PD law acts alone, then falling "
                   "once the internal model is fed.",
}


def _by_gamma(cases: Sequence[dict[str, Any]]) -> dict[float, dict[str, list[dict[str, Any]]]]:
    table: dict[float, dict[str, list[dict[str, Any]]]] = {}
    for c in cases:
        table.setdefault(float(c["gamma"]), {}).setdefault(c["scheme"], []).append(c)
    return dict(sorted(table.items()))


def summary_table(cases: Sequence[dict[str, Any]]) -> str:
    """Per uncertainty level, the worst over the seeds of each error (plain text, aligned)."""
    lines = [
        f"{'gamma':>6}  {'seeds':>5}  {'PID max err':>12}  {'RC max err':>12}  {'PID via err':>12}  {'RC via err':>12}"
        f"  {'RC < PID':>8}",
    ]
    for gamma, schemes in _by_gamma(cases).items():
        pid, rc = schemes.get("pid", []), schemes.get("rc", [])
        wins = _wins(pid, rc)
        lines.append(
            f"{gamma:>6g}  {len(rc):>5}  {_worst(pid, 'max_error'):>12.3e}  {_worst(rc, 'max_error'):>12.3e}  "
            f"{_worst(pid, 'via_error'):>12.3e}  {_worst(rc, 'via_error'):>12.3e}  {wins:>8}"
        )
    lines.append("(errors in rad, 10th cycle, worst over the seeds; 'RC < PID': seeds where RC's max error is smaller)")
    return "\n".join(lines)


def acceptance_checks(cases: Sequence[dict[str, Any]], case: PaperCase) -> list[tuple[str, bool, str]]:
    """The reproduction checks on the table of cases: (what, passed, measured)."""
    checks = []
    nominal = [c for c in cases if c["scheme"] == "rc" and float(c["gamma"]) == 0.0]
    if nominal:
        per_cycle = np.array(nominal[0]["via_error_per_cycle"])
        last = float(per_cycle[-1])
        checks.append(("nominal RC via-point error at the last cycle < 1e-7 rad", last < 1e-7, f"{last:.2e} rad"))
        tail = per_cycle[case.rc_on_cycle:]
        falling = bool(np.all(np.diff(tail) < 0))
        checks.append((
            f"nominal RC via-point error decreasing every cycle from cycle {case.rc_on_cycle + 1}", falling,
            ", ".join(f"{v:.1e}" for v in tail),
        ))
    by_gamma = _by_gamma(cases)
    if 0.5 in by_gamma:
        pid, rc = by_gamma[0.5].get("pid", []), by_gamma[0.5].get("rc", [])
        wins = _wins(pid, rc)
        checks.append(("gamma = 0.5: RC max error < PID max error for every seed", wins == f"{len(rc)}/{len(rc)}", wins))
    return checks


def write_report(
    path: Path, results: "PaperResults", case: PaperCase, quick: bool, options: SimulationOptions
) -> Path:
    """Write report.md next to the figures (links are relative)."""
    path = Path(path)
    lines = [
        "# Repetitive control of nonlinear systems via feedback linearization: reproduction",
        "",
        "Two-link arm of the paper (Table 1, viscous friction in the plant only), inverse-dynamics control with "
        "PID (eq. 17, integral scheme) or PD (eq. 16) inside the repetitive loop of Fig. 2 (RC scheme), "
        f"all error roots at -8. Cubic B-spline through {case.n_points} via-points, T = {case.knot_span_s:g} s, "
        f"tau = {case.period_s:g} s, FIR r = {case.fir_r}, Kp = {case.kp:g}, RC fed from cycle {case.rc_on_cycle}, "
        f"{case.cycles} cycles, the last one measured. Errors are those of the case file: *max error* = max over the "
        "last cycle and both joints of |q*(t) - q(t)| with q* the exact interpolating spline; *via-point error* = max "
        f"over the via-points of the last cycle of |q*_k - q(kT)|. Integrator: {integrator_text(options)}.",
        "",
        "## Summary (worst over the seeds)",
        "",
        "```",
        summary_table(results.cases),
        "```",
        "",
        "## Reproduction checks",
        "",
        "| check | result | measured |",
        "|---|---|---|",
    ]
    for what, ok, measured in acceptance_checks(results.cases, case):
        lines.append(f"| {what} | {'pass' if ok else '**FAIL**'} | {measured} |")
    lines += ["", "## Every run", "", "| gamma | seed | PID max error | RC max error | PID via-point error | "
              "RC via-point error |", "|---|---|---|---|---|---|"]
    runs = {(c["scheme"], float(c["gamma"]), c["seed"]): c for c in results.cases}
    for gamma, seed in sorted({(g, k) for _, g, k in runs}):
        pid, rc = runs.get(("pid", gamma, seed)), runs.get(("rc", gamma, seed))
        cells = [_cell(pid, "max_error"), _cell(rc, "max_error"), _cell(pid, "via_error"), _cell(rc, "via_error")]
        lines.append(f"| {gamma:g} | {seed} | " + " | ".join(cells) + " |")
    lines.append("(rad, 10th cycle)")
    lines += ["", "## RC via-point error per cycle (seed 0)", "",
              "| gamma | " + " | ".join(str(k + 1) for k in range(case.cycles)) + " |",
              "|---|" + "---|" * case.cycles]
    for gamma, schemes in _by_gamma(results.cases).items():
        rc0 = [c for c in schemes.get("rc", []) if c["seed"] == 0]
        if rc0:
            lines.append(f"| {gamma:g} | " + " | ".join(f"{v:.1e}" for v in rc0[0]["via_error_per_cycle"]) + " |")
    lines += ["", "## Fig. 9 sweep", ""]
    if results.sweep:
        lines += _sweep_tables(results.sweep)
    else:
        lines.append("Skipped (`--quick`). Run `blockrc paper` without `--quick` for the Fig. 9 grid.")
    if results.comparison is not None:
        c = results.comparison
        lines += ["", "## Against the reference path", "",
                  f"Every case and sweep cell also ran on the reference path; {c.format()}. "
                  f"Largest difference at {c.worst}."]
    lines += ["", "## Figures", ""]
    for role, caption in FIGURE_CAPTIONS.items():
        if role in results.files:
            lines += [f"![{caption}]({results.files[role].name})", "", f"*{caption}*", ""]
    lines += ["## Wall time", "", "| step | s |", "|---|---|"]
    lines += [f"| {step} | {s:.1f} |" for step, s in results.timings_s.items()]
    path.write_text("\n".join(lines) + "\n")
    return path


def integrator_text(options: SimulationOptions) -> str:
    """How the runs were integrated, in words."""
    if options.whole_run:
        compiled = "compiled to C" if options.jit else "on CasADi's virtual machine"
        return (f"classical Runge-Kutta (RK4), fixed steps of at most {options.step_s:g} s, the whole run "
                f"{compiled}")
    return f"CVODES, rtol {options.rtol:g}, atol {options.atol:g}"


def _sweep_tables(sweep: Sequence[dict[str, Any]]) -> list[str]:
    gammas = sorted({float(r["gamma"]) for r in sweep})
    spans = sorted({float(r["T"]) for r in sweep})
    value = {(r["scheme"], float(r["gamma"]), float(r["T"])): r["max_error"] for r in sweep}
    lines = []
    for scheme, title in (("pid", "(a) integral control"), ("rc", "(b) repetitive control")):
        lines += [f"Max error [mrad], {title}, max over the draws:", "",
                  "| T \\ gamma | " + " | ".join(f"{g:g}" for g in gammas) + " |", "|---|" + "---|" * len(gammas)]
        for T in spans:
            cells = [value.get((scheme, g, T)) for g in gammas]
            lines.append(f"| {T:g} | " + " | ".join("" if v is None else f"{1e3 * v:.2f}" for v in cells) + " |")
        lines.append("")
    ratio = [value[("pid", g, T)] / value[("rc", g, T)] for g in gammas for T in spans
             if ("pid", g, T) in value and ("rc", g, T) in value]
    if ratio:
        lines.append(f"PID / RC max-error ratio over the grid: min {min(ratio):.2f}, median {np.median(ratio):.2f}, "
                     f"max {max(ratio):.2f}.")
    return lines


def _cell(row: Any, key: str) -> str:
    return "" if row is None else f"{row[key]:.3e}"


def _worst(rows: Sequence[dict[str, Any]], key: str) -> float:
    return max((float(r[key]) for r in rows), default=float("nan"))


def _wins(pid: Sequence[dict[str, Any]], rc: Sequence[dict[str, Any]]) -> str:
    pid_by_seed = {r["seed"]: r["max_error"] for r in pid}
    paired = [r for r in rc if r["seed"] in pid_by_seed]
    wins = sum(r["max_error"] < pid_by_seed[r["seed"]] for r in paired)
    return f"{wins}/{len(paired)}"
