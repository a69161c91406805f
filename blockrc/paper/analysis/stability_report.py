"""A self-contained HTML stability report (figures embedded as base64 PNG).

:func:`stability_report` computes every section and :func:`render_html`
writes one HTML file with inline CSS and ``data:image/png;base64`` images:
viewing it needs no network and no other file.

Sections: condition (13) for ``d = 3``, ``r = 1..8``, the exact inverse and the
cyclic inverse; the Kp range for ``r = 4``; a gain outside the range, with the
nominal loop (Fig. 3) and the nominal arm loop simulated to show the
divergence; Nyquist plots for several ``r`` and ``d``; the real loop's lifted
map for ``gamma = 0.5``, seeds 0-4, predicted against simulated rates; and,
for a model file, its linearisation with Bode and Nyquist plots.
"""

from __future__ import annotations

import base64
import html
import io
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Optional, Sequence

import numpy as np
from tqdm import tqdm

from ...errors import BlockrcError, ParameterError
from ...framework.diagram import Diagram
from ..case import PaperCase
from ..runs import run_case
from ...analysis import plots
from ...analysis.condition13 import Condition13, KpRange, check_condition_13, kp_range
from .convergence import RateComparison, compare_rates
from ...analysis.loop_function import LoopFunction
from .nominal_loop import nominal_via_errors
from .report_cache import cache_key, cached

#: Gain outside the range of (13) used to show divergence.
UNSTABLE_KP = 2.5
#: Cycles of the divergence runs.
DIVERGENCE_CYCLES = 10


def figure_png(fig: Any) -> str:
    """A matplotlib figure as a base64 PNG string (the figure is closed if pyplot holds it)."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=100)
    if fig.canvas.manager is not None:  # made through pyplot
        import matplotlib.pyplot as plt

        plt.close(fig)
    return base64.b64encode(buffer.getvalue()).decode("ascii")


@dataclass
class StabilityReport:
    """Everything the HTML report shows."""

    case: PaperCase
    table: list[Condition13] = field(default_factory=list)
    range_r4: Optional[KpRange] = None
    unstable: Optional[Condition13] = None
    nominal_errors: dict[str, np.ndarray] = field(default_factory=dict)
    rates: list[RateComparison] = field(default_factory=list)
    figures: dict[str, str] = field(default_factory=dict)
    model_section: Optional[dict[str, Any]] = None
    #: Where the paper analysis was cached (None: computed without the cache).
    cache_file: Optional[Path] = None


def stability_report(
    case: Optional[PaperCase] = None, seeds: Sequence[int] = range(5), gamma: float = 0.5,
    model: Optional[Diagram] = None, progress: bool = True, *, open_at: Optional[str] = None,
    input_at: Optional[str] = None, time_s: float = 0.0, outputs: Sequence[str] = (), use_cache: bool = True,
) -> StabilityReport:
    """Compute the report's numbers and figures.

    Parameters
    ----------
    case : PaperCase, optional
        Default: the packaged case.
    seeds, gamma : sequence of int, float
        The draws and uncertainty level of the lifted-map section.
    model : Diagram, optional
        A diagram to linearise (its section comes last).
    progress : bool
        Progress bar on stderr.
    open_at : str, optional
        Open the model's loop at this input port (:func:`~.loop_opening.open_loop_at`)
        and show its loop transfer function.
    input_at : str, optional
        Drive the model at this input port instead (the wire into it cut, as for
        ``open_at``) and show the response from it to the exported outputs.
    time_s : float
        Operating time of the model's linearisation [s].
    outputs : sequence of str
        Exported outputs of the model to plot (default: all).
    use_cache : bool
        Read and write the paper analysis in the cache (:mod:`.report_cache`).
    """
    case = case or PaperCase.from_file()
    seeds = list(seeds)
    rep, cache_file = cached(cache_key(case, seeds, gamma), lambda: _paper_analysis(case, seeds, gamma, progress),
                             use_cache)
    rep.cache_file = cache_file
    if model is not None:
        rep.model_section = _model_section(model, open_at, input_at, time_s, outputs)
    return rep


def _paper_analysis(case: PaperCase, seeds: Sequence[int], gamma: float, progress: bool) -> StabilityReport:
    """Everything of the report that depends only on the case (cached by :func:`stability_report`)."""
    rep = StabilityReport(case)
    T, d = case.knot_span_s, case.degree
    steps = 6 + len(seeds)
    bar = tqdm(total=steps, desc="stability report", disable=not progress, unit="step")
    loops = [LoopFunction.truncated(d, r, 1.0, T) for r in range(1, 9)]
    loops += [LoopFunction.exact(d, 1.0, T), LoopFunction.cyclic(d, case.n_points, 1.0, T)]
    rep.table = [check_condition_13(loop) for loop in loops]
    bar.update()
    r4 = LoopFunction.truncated(d, case.fir_r, 1.0, T)
    rep.range_r4 = kp_range(r4)
    rep.unstable = check_condition_13(r4.with_kp(UNSTABLE_KP))
    bar.update()
    rep.nominal_errors["Fig. 3 loop, Kp = 1"] = nominal_via_errors(case, 1.0, DIVERGENCE_CYCLES)
    rep.nominal_errors[f"Fig. 3 loop, Kp = {UNSTABLE_KP:g}"] = nominal_via_errors(case, UNSTABLE_KP, DIVERGENCE_CYCLES)
    bar.update()
    arm_case = case.with_(cycles=DIVERGENCE_CYCLES)
    for kp in (1.0, UNSTABLE_KP):
        run, _ = run_case(arm_case, "rc", 0.0, 0, kp=kp)
        rep.nominal_errors[f"nominal arm loop (gamma = 0), Kp = {kp:g}"] = np.asarray(run.metrics.via_error_per_cycle)
    bar.update()
    rep.figures["divergence"] = figure_png(plots.decay_figure(
        [(k, v, "o-" if "Fig. 3" in k else "s--") for k, v in rep.nominal_errors.items()],
        f"Kp = {UNSTABLE_KP:g} violates (13): the nominal loops diverge",
    ))
    nyquist_loops = [LoopFunction.truncated(3, r, 1.0, T) for r in (1, 2, 4)]
    nyquist_loops += [LoopFunction.truncated(5, 2, 1.0, T), LoopFunction.truncated(7, 3, 1.0, T)]
    nyquist_loops += [LoopFunction.truncated(3, 4, UNSTABLE_KP, T)]
    rep.figures["nyquist"] = figure_png(plots.nyquist_figure(nyquist_loops))
    bar.update()
    for seed in seeds:
        rep.rates.append(compare_rates(case, gamma, seed))
        bar.update()
    if rep.rates:
        first = rep.rates[0]
        a, b = first.first_cycle, first.last_cycle
        rho = first.spectral_radius
        envelope = rate_envelope(first.simulated_errors, rho, a, b)
        rep.figures["lifted_decay"] = figure_png(plots.decay_figure(
            [
                ("simulation (blockrc, compiled)", first.simulated_errors, "ko-"),
                (f"linear lifted model from cycle {a}", [np.nan] * (a - 1) + list(first.predicted_errors), "b^--"),
                ("linear lifted model from the start of learning",
                 [np.nan] * (case.rc_on_cycle - 1) + list(first.a_priori_errors), "gx:"),
                (f"envelope C·ρ(M)^n of the simulated cycles {a}-{b}", [np.nan] * (a - 1) + list(envelope), "r-"),
            ],
            f"real loop, gamma = {first.gamma:g}, seed {first.seed}: via-point error per cycle",
        ))
        lm = first.lifted
        assert lm is not None
        rep.figures["eigenvalues"] = figure_png(plots.eigenvalue_figure(
            np.linalg.eigvals(lm.monodromy), lm.spectral_radius, f"eigenvalues of the monodromy M (seed {first.seed})"
        ))
    bar.update()
    bar.close()
    return rep


def rate_envelope(errors: Sequence[float], rho: float, first_cycle: int, last_cycle: int) -> np.ndarray:
    """The least ``C rho^n`` above ``errors`` on cycles ``first_cycle..last_cycle`` (1-based), on those cycles.

    ``C = max_n e_n / rho^(n - first_cycle)``: a line of slope ``rho`` per cycle on a log
    scale that touches the simulated errors from above.
    """
    e = np.asarray(errors, dtype=float)[first_cycle - 1: last_cycle]
    steps = rho ** np.arange(e.size, dtype=float)
    return float(np.max(e / steps)) * steps


def _model_section(
    model: Diagram, open_at: Optional[str], input_at: Optional[str], time_s: float, shown_outputs: Sequence[str] = (),
) -> dict[str, Any]:
    import control

    from ...analysis.linearize import linearize
    from ...analysis.loop_opening import LOOP_INPUT, LOOP_RETURN, open_loop_at

    if open_at and input_at:
        raise ParameterError("give either a loop opening or an input point, not both", block=model.name,
                             found=f"open_at={open_at!r}, input_at={input_at!r}")
    cut = open_at or input_at
    section: dict[str, Any] = {"name": model.name, "open_at": open_at, "input_at": input_at, "time_s": time_s}
    try:
        sys = linearize(open_loop_at(model, cut) if cut else model, time_s=time_s)
    except BlockrcError as exc:
        section["error"] = str(exc)
        return section
    section["summary"] = _system_summary(sys)
    poles = np.asarray(control.poles(sys), dtype=complex)
    section["poles"] = [complex(p) for p in poles]
    if cut:
        point = cut.replace(".", ":")
        inputs = [i for i, n in enumerate(sys.input_labels) if n.startswith(LOOP_INPUT)]
        returns = [i for i, n in enumerate(sys.output_labels) if n.startswith(LOOP_RETURN)]
        names = [f"{point}[{k}]" if len(inputs) > 1 else point for k in range(len(inputs))]
    if open_at:
        loop = -sys[returns, inputs]
        system = control.ss(loop.A, loop.B, loop.C, loop.D, loop.dt, inputs=names, outputs=names, name="L")
        closed = np.linalg.eigvals(sys.A + sys.B[:, inputs] @ np.linalg.solve(
            np.eye(len(inputs)) - sys.D[np.ix_(returns, inputs)], sys.C[returns])) if sys.nstates else np.zeros(0)
        section["closed_loop_max_pole"] = float(np.max(np.abs(closed))) if closed.size else 0.0
        title = f"loop transfer function L at {open_at} (negative feedback: closed loop 1 + L)"
    elif input_at:
        outputs = [i for i, n in enumerate(sys.output_labels) if i not in returns
                   and (not shown_outputs or n.split("[")[0] in shown_outputs)]
        part = sys[outputs, inputs]
        system = control.ss(part.A, part.B, part.C, part.D, part.dt, inputs=names,
                            outputs=[sys.output_labels[i] for i in outputs], name="G")
        title = f"from the input point {input_at} to the exported outputs"
    else:
        keep = [i for i, n in enumerate(sys.output_labels) if not shown_outputs or n.split("[")[0].split("@")[0]
                in shown_outputs]
        system, title = sys[keep, list(range(sys.ninputs))], "from the exported inputs to the exported outputs"
    section["title"] = title
    if system.ninputs and system.noutputs:
        section["bode"] = figure_png(plots.bode_figure(system, title))
        section["nyquist"] = figure_png(plots.loop_nyquist_figure(system, critical_point=-1.0 if open_at else None))
    return section


def _system_summary(sys: Any) -> str:
    kind = "continuous" if sys.dt == 0 else f"discrete, dt = {sys.dt:g} s"
    lines = [f"{sys.nstates} states, {sys.ninputs} inputs, {sys.noutputs} outputs ({kind})",
             f"inputs:  {', '.join(sys.input_labels)}", f"outputs: {', '.join(sys.output_labels)}"]
    return "\n".join(lines)


# ---------------------------------------------------------------- HTML
_CSS = """
body { font-family: sans-serif; margin: 2em auto; max-width: 1150px; color: #222; }
table { border-collapse: collapse; margin: 1em 0; font-size: 0.9em; }
th, td { border: 1px solid #bbb; padding: 0.3em 0.6em; text-align: right; }
th { background: #eee; }
td.text { text-align: left; }
.ok { color: #176317; font-weight: bold; }
.bad { color: #b00; font-weight: bold; }
img { max-width: 100%; border: 1px solid #ddd; margin: 0.5em 0; }
pre { background: #f6f6f6; padding: 0.8em; overflow-x: auto; font-size: 0.8em; }
"""


def _img(data: str, alt: str) -> str:
    return f'<img alt="{html.escape(alt)}" src="data:image/png;base64,{data}">'


def _verdict(ok: bool, yes: str = "yes", no: str = "no") -> str:
    return f'<span class="{"ok" if ok else "bad"}">{yes if ok else no}</span>'


def render_html(rep: StabilityReport) -> str:
    """The report as one self-contained HTML document."""
    case = rep.case
    h: list[str] = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
                    "<title>blockrc stability report</title>", f"<style>{_CSS}</style></head><body>"]
    h.append("<h1>Stability of the B-spline repetitive loop</h1>")
    h.append(f"<p>Case file: d = {case.degree}, T = {case.knot_span_s:g} s, N = {case.n_points} via-points, "
             f"FIR r = {case.fir_r}, Kp = {case.kp:g}. Condition (13): |L(e<sup>jωT</sup>) − 1| &lt; 1 for "
             "ω ∈ [0, π/T], L(z) = H(z) Kp z<sup>m</sup> Z{H<sub>0</sub>(s) M<sup>d</sup>(s)}.</p>")
    h.append("<h2>Condition (13)</h2>")
    if rep.table:
        h.append(f"<p>Method: {html.escape(rep.table[0].method)}. <em>Certified</em> means the rigorous "
                 "Bernstein grid bound confirms the exact maximum and proves the verdict on the whole interval.</p>")
    h.append("<table><tr><th>H(z)</th><th>max |L − 1|</th><th>ω at max [rad/s]</th><th>margin</th>"
             "<th>rigorous bound</th><th>python-control grid max</th><th>(13)</th><th>certified</th></tr>")
    for row in rep.table:
        h.append(f'<tr><td class="text">d={row.degree}, {html.escape(row.label)}</td><td>{row.max_abs_L_minus_1:.6e}</td>'
                 f"<td>{row.omega_at_max:.4f}</td><td>{row.margin:.6f}</td><td>{row.bernstein_bound:.6e}</td>"
                 f"<td>{row.grid_max:.6e}</td><td>{_verdict(row.satisfied, 'holds', 'violated')}</td>"
                 f"<td>{_verdict(row.certified)}</td></tr>")
    h.append("</table>")
    if rep.range_r4 is not None:
        g = rep.range_r4
        h.append(f"<h2>Range of Kp for r = {case.fir_r}</h2>")
        h.append(f"<p>Λ = L/Kp = H·W lies in [{g.lambda_min:.9f}, {g.lambda_max:.9f}] on the unit circle, so "
                 f"(13) holds exactly for <b>0 &lt; Kp &lt; 2 / max Λ = {g.high:.9f}</b> "
                 f"(max Λ at ω = {g.omega_at_lambda_max:.4f} rad/s).</p>")
    if rep.unstable is not None:
        u = rep.unstable
        h.append(f"<h2>A gain outside the range: Kp = {u.kp:g}</h2>")
        h.append(f"<p>max |L − 1| = {u.max_abs_L_minus_1:.6f} at ω = {u.omega_at_max:.4f} rad/s: condition (13) is "
                 f"{_verdict(u.satisfied, 'satisfied', 'VIOLATED')} (certified: {_verdict(u.certified)}). "
                 "Simulations of the nominal loop confirm the divergence:</p>")
        h.append("<table><tr><th>run</th>" + "".join(f"<th>cycle {i}</th>" for i in range(1, DIVERGENCE_CYCLES + 1)) + "</tr>")
        for name, values in rep.nominal_errors.items():
            h.append(f'<tr><td class="text">{html.escape(name)}</td>' + "".join(f"<td>{v:.2e}</td>" for v in values) + "</tr>")
        h.append("</table>")
        h.append("<p>Fig. 3 loop: the generator Z{H<sub>0</sub>M<sup>d</sup>} as the plant (the nominal arm tracks it "
                 "exactly), learning from cycle 1. Nominal arm loop: Fig. 2 with γ = 0 (friction in the plant only), "
                 f"learning from cycle {case.rc_on_cycle}.</p>")
        if "divergence" in rep.figures:
            h.append(_img(rep.figures["divergence"], "divergence of the nominal loop"))
    if "nyquist" in rep.figures:
        h.append("<h2>Nyquist plots</h2><p>L is real on the unit circle (H and W are symmetric), so each curve "
                 "is a segment of the real axis; the right panel shows its distance from the centre of the disk.</p>")
        h.append(_img(rep.figures["nyquist"], "Nyquist plots of L"))
    if rep.rates:
        a, b = rep.rates[0].first_cycle, rep.rates[0].last_cycle
        h.append(f"<h2>The real loop (Fig. 2): lifted map, γ = {rep.rates[0].gamma:g}</h2>")
        h.append("<p>The nonlinear loop (arm with friction, inverse-dynamics PD with the uncertain model, generator, "
                 "FIR, internal model) linearised along its converged periodic orbit with CasADi sensitivities. "
                 "ρ(M): spectral radius of the monodromy (asymptotic rate per cycle); ‖Φ‖<sub>2</sub>, ρ(Φ): the "
                 "steady-state lifted error map Φ = I + Kp G from via-point corrections to via-point errors. "
                 f"Rates: geometric mean of successive per-cycle via-point errors over cycles {a}..{b}; "
                 f"<em>predicted</em>: linear lifted model from the simulated loop state at cycle {a}; "
                 "<em>a priori</em>: linear model from the start of learning (no simulation input).</p>")
        h.append("<table><tr><th>seed</th><th>ρ(M)</th><th>‖Φ‖<sub>2</sub></th><th>ρ(Φ)</th><th>predicted</th>"
                 "<th>simulated</th><th>|pred − sim| / sim</th><th>a priori</th></tr>")
        for c in rep.rates:
            h.append(f"<tr><td>{c.seed}</td><td>{c.spectral_radius:.4f}</td><td>{c.norm2:.4f}</td>"
                     f"<td>{c.error_map_spectral_radius:.4f}</td><td>{c.predicted_rate:.4f}</td>"
                     f"<td>{c.simulated_rate:.4f}</td><td>{_verdict(c.relative_difference < 0.1, f'{100 * c.relative_difference:.2f} %', f'{100 * c.relative_difference:.2f} %')}</td>"
                     f"<td>{c.a_priori_rate:.4f}</td></tr>")
        h.append("</table>")
        for key, alt in (("lifted_decay", "via-point error decay"), ("eigenvalues", "monodromy eigenvalues")):
            if key in rep.figures:
                h.append(_img(rep.figures[key], alt))
    if rep.model_section is not None:
        m = rep.model_section
        h.append(f"<h2>Model {html.escape(m['name'])}: linearisation</h2>")
        where = f"operating time {m['time_s']:g} s"
        if m.get("open_at"):
            where += f", loop opened at <code>{html.escape(m['open_at'])}</code>"
        if m.get("input_at"):
            where += f", driven at the input port <code>{html.escape(m['input_at'])}</code>"
        h.append(f"<p>{where}. Sampled-data diagrams are linearised into their exact discrete equivalent at the base "
                 "period (docs/stability.md, section 3).</p>")
        if "error" in m:
            h.append(f"<p>Not linearised:</p><pre>{html.escape(m['error'])}</pre>")
        else:
            h.append(f"<pre>{html.escape(m['summary'])}</pre>")
            poles = np.asarray(m["poles"], dtype=complex)
            if poles.size:
                h.append(f"<p>{poles.size} poles, largest modulus {np.max(np.abs(poles)):.6f}.")
                if "closed_loop_max_pole" in m:
                    ok = m["closed_loop_max_pole"] <= 1 + 1e-9
                    h.append(f" Closing the opened loop again gives poles of modulus up to "
                             f"{m['closed_loop_max_pole']:.6f} ({_verdict(ok, 'no pole outside the unit circle', 'unstable')}).")
                h.append("</p>")
            for key, title in (("bode", "Bode plot"), ("nyquist", "Nyquist plot")):
                if key in m:
                    h.append(f"<h3>{title}: {html.escape(m['title'])}</h3>")
                    h.append(_img(m[key], f"{title} of the model"))
    h.append("<p><small>Generated by blockrc (<code>blockrc report</code>); see docs/stability.md.</small></p>")
    h.append("</body></html>")
    return "\n".join(h)
