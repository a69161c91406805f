"""The paper's Fig. 5-9 as PNG files (matplotlib, Agg backend).

Every function takes data that is already computed (:class:`Trace` for the time
histories of one run, sweep rows for Fig. 9) and writes one PNG; none of them
simulates. The layout follows the paper: two panels, (a) integral scheme and
(b) repetitive scheme, time in cycles ``t / tau``, one line per joint.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Optional, Sequence

import numpy as np

from ..simulation import SimulationResult
from ..splines import periodic_bspline
from .case import PaperCase

#: Line colours of joint 1 and joint 2.
JOINT_COLOURS = ("tab:blue", "tab:red")
SCHEME_TITLES = {"pid": "integral control (PID, eq. 17)", "rc": "repetitive control (PD, eq. 16, + RC)"}
DPI = 120


@dataclass(frozen=True)
class Trace:
    """The time history of one run, sampled for plotting.

    Attributes
    ----------
    scheme : str
        ``"pid"`` or ``"rc"``.
    gamma : float
        Uncertainty level.
    seed : int
        Seed of the controller's model.
    period_s : float
        ``tau = N T`` [s].
    t : ndarray, shape (n,)
        Times [s].
    q, q_ref : ndarray, shape (n, 2)
        Joint angles and the exact reference spline ``q*(t)`` [rad].
    t_via : ndarray, shape (K,)
        Via-point times ``k T`` [s].
    q_via_ref, q_via : ndarray, shape (K, 2)
        Via-points ``q*_k`` and the joint angles there [rad].
    """

    scheme: str
    gamma: float
    seed: int
    period_s: float
    t: np.ndarray
    q: np.ndarray
    q_ref: np.ndarray
    t_via: np.ndarray
    q_via_ref: np.ndarray
    q_via: np.ndarray

    @classmethod
    def from_result(
        cls, result: SimulationResult, case: PaperCase, scheme: str, gamma: float, seed: int, points_per_span: int = 40
    ) -> "Trace":
        """Sample ``result`` (output ``q``) on a grid of ``points_per_span`` per knot span."""
        spans = case.cycles * case.n_points
        t = np.linspace(0.0, spans * case.knot_span_s, spans * points_per_span + 1)
        ref = periodic_bspline(case.exact_control_points, case.degree, case.knot_span_s)
        t_via = np.arange(spans) * case.knot_span_s
        return cls(
            scheme, gamma, seed, case.period_s, t, result.sample("q", t), np.asarray(ref(t)).T,
            t_via, np.tile(case.via_points.T, (case.cycles, 1)), result.sample("q", t_via),
        )

    @property
    def error(self) -> np.ndarray:
        """``q*(t) - q(t)`` [rad], shape (n, 2)."""
        return self.q_ref - self.q

    @property
    def via_error(self) -> np.ndarray:
        """``q*_k - q(t_k)`` [rad], shape (K, 2)."""
        return self.q_via_ref - self.q_via


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _uncertainty(gamma: float) -> str:
    return f"\u00b1{100 * gamma:g} %"


def _save(fig: Any, path: Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DPI)
    _pyplot().close(fig)
    return path


def _two_panels(plt: Any, height: float = 6.0) -> tuple[Any, Any]:
    fig, axes = plt.subplots(2, 1, figsize=(8.0, height), sharex=True, constrained_layout=True)
    return fig, axes


def plot_trajectories(pid: Trace, rc: Trace, path: Path) -> Path:
    """Fig. 5: reference ``q*(t)`` and joint angles ``q(t)``, (a) PID, (b) RC."""
    plt = _pyplot()
    fig, axes = _two_panels(plt)
    for ax, trace, letter in zip(axes, (pid, rc), "ab"):
        cycles = trace.t / trace.period_s
        for j in range(2):
            ax.plot(cycles, trace.q_ref[:, j], "--", color="k", lw=1.0, label="$q^\\star(t)$" if j == 0 else None)
            ax.plot(cycles, trace.q[:, j], color=JOINT_COLOURS[j], lw=1.0, label=f"$q_{j + 1}(t)$")
        ax.plot(trace.t_via / trace.period_s, trace.q_via_ref, "o", color="k", ms=2.5)
        ax.set_title(f"({letter}) {SCHEME_TITLES[trace.scheme]}, uncertainty {_uncertainty(trace.gamma)}")
        ax.set_ylabel("[rad]")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=8, ncol=3)
    axes[-1].set_xlabel("$t/\\tau$")
    fig.suptitle("Fig. 5  Reference trajectory and joint positions")
    return _save(fig, path)


def plot_errors(pid: Trace, rc: Trace, path: Path, figure: str = "Fig. 6") -> Path:
    """Fig. 6 / Fig. 8: tracking error ``q*(t) - q(t)``, (a) PID, (b) RC, on one y-scale.

    Left: all cycles; right: the last (measured) cycle. Each column shares its
    y-axis between PID and RC, so the panels compare at a glance (the point of the
    figure: RC is smaller once it has learned).
    """
    plt = _pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(11.0, 6.2), sharex="col", sharey="col", constrained_layout=True,
                             gridspec_kw={"width_ratios": [2.2, 1]})
    for row, trace, letter in zip(axes, (pid, rc), "ab"):
        cycles = trace.t / trace.period_s
        last = int(round(trace.t[-1] / trace.period_s))
        tail = cycles >= last - 1 - 1e-12
        for j in range(2):
            row[0].plot(cycles, trace.error[:, j], color=JOINT_COLOURS[j], lw=1.0, label=f"$e_{j + 1}(t)$")
            row[1].plot(cycles[tail], trace.error[tail, j], color=JOINT_COLOURS[j], lw=1.0)
        worst = float(np.max(np.abs(trace.error[tail])))
        row[0].set_title(f"({letter}) {SCHEME_TITLES[trace.scheme]}, uncertainty {_uncertainty(trace.gamma)}")
        row[1].set_title(f"({letter}) cycle {last}: max |error| {worst:.2e} rad", fontsize=10)
        row[0].set_ylabel("$q^\\star - q$ [rad]")
        for ax in row:
            ax.axhline(0.0, color="k", lw=0.5)
            ax.grid(True, alpha=0.3)
        row[0].legend(loc="upper right", fontsize=8)
    axes[-1][0].set_xlabel("$t/\\tau$")
    axes[-1][1].set_xlabel("$t/\\tau$ (last cycle)")
    fig.suptitle(f"{figure}  Tracking error (same scale for both schemes)")
    return _save(fig, path)


def plot_last_cycle_errors(small: Trace, large: Trace, path: Path, cycle: int) -> Path:
    """Fig. 7: RC tracking error during cycle ``cycle`` (1-based), (a) small, (b) large uncertainty."""
    plt = _pyplot()
    fig, axes = _two_panels(plt)
    for ax, trace, letter in zip(axes, (small, large), "ab"):
        start, stop = (cycle - 1) * trace.period_s, cycle * trace.period_s
        keep = (trace.t >= start - 1e-12) & (trace.t <= stop + 1e-12)
        via = (trace.t_via >= start - 1e-12) & (trace.t_via < stop - 1e-12)
        cycles = trace.t[keep] / trace.period_s
        for j in range(2):
            ax.plot(cycles, trace.error[keep, j], color=JOINT_COLOURS[j], lw=1.0, label=f"$e_{j + 1}(t)$")
            ax.plot(trace.t_via[via] / trace.period_s, trace.via_error[via, j], "o", color=JOINT_COLOURS[j], ms=4,
                    mfc="none")
        worst = np.max(np.abs(trace.via_error[via]))
        ax.set_title(f"({letter}) uncertainty {_uncertainty(trace.gamma)}: via-point error {worst:.1e} rad (circles)")
        ax.axhline(0.0, color="k", lw=0.5)
        ax.set_ylabel("$q^\\star - q$ [rad]")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("$t/\\tau$")
    fig.suptitle(f"Fig. 7  Tracking error with RC during the {cycle}th cycle")
    return _save(fig, path)


def plot_sweep(rows: Sequence[dict[str, Any]], path: Path) -> Path:
    """Fig. 9: maximum error over (gamma, T), (a) PID, (b) RC, as heat maps on one log scale."""
    from matplotlib.colors import LogNorm

    plt = _pyplot()
    gammas = sorted({float(r["gamma"]) for r in rows})
    spans = sorted({float(r["T"]) for r in rows})
    grids = {}
    for scheme in ("pid", "rc"):
        grid = np.full((len(spans), len(gammas)), np.nan)
        for r in rows:
            if r["scheme"] == scheme:
                grid[spans.index(float(r["T"])), gammas.index(float(r["gamma"]))] = r["max_error"]
        grids[scheme] = grid
    grids = {k: 1e3 * g for k, g in grids.items()}  # mrad: the numbers in the cells and the colour bar agree
    values = np.concatenate([g[np.isfinite(g)] for g in grids.values()])
    norm = LogNorm(vmin=max(float(values.min()), 1e-9), vmax=float(values.max()))
    fig, axes = plt.subplots(1, 2, figsize=(14.0, 6.0), constrained_layout=True, sharey=True)
    image = None
    for ax, scheme, letter in zip(axes, ("pid", "rc"), "ab"):
        image = ax.pcolormesh(_edges(gammas), _edges(spans), grids[scheme], norm=norm, cmap="viridis", shading="flat")
        for i, T in enumerate(spans):
            for k, g in enumerate(gammas):
                v = grids[scheme][i, k]
                if np.isfinite(v):
                    colour = "w" if norm(v) < 0.55 else "k"
                    ax.text(g, T, f"{v:.3g}" if v < 100 else f"{v:.0f}", ha="center", va="center", fontsize=8.5,
                            color=colour)
        ax.set_title(f"({letter}) {SCHEME_TITLES[scheme]}")
        ax.set_xlabel("uncertainty $\\gamma$")
        ax.set_xticks(gammas[:: max(1, len(gammas) // 6)])
    axes[0].set_ylabel("knot span $T$ [s]")
    axes[0].set_yticks(spans)
    fig.colorbar(image, ax=axes, label="max error [mrad] (the numbers in the cells)")
    fig.suptitle("Fig. 9  Maximum tracking error (10th cycle, max over draws)")
    return _save(fig, path)


def plot_convergence(rows: Sequence[dict[str, Any]], path: Path, rc_on_cycle: Optional[int] = None) -> Path:
    """Via-point error per cycle of every RC run (log scale): the learning at work."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(8.0, 4.0), constrained_layout=True)
    colours: dict[Any, Any] = {}
    for r in rows:
        if r["scheme"] != "rc":
            continue
        g = float(r["gamma"])
        colour = colours.setdefault(g, f"C{len(colours)}")
        cycles = np.arange(1, len(r["via_error_per_cycle"]) + 1)
        ax.semilogy(cycles, r["via_error_per_cycle"], "o-", color=colour, ms=3, lw=0.8,
                    label=f"\u03b3 = {g:g}" if r["seed"] == 0 else None)
    if rc_on_cycle is not None:
        ax.axvline(rc_on_cycle - 0.5, color="k", lw=0.8, ls=":", label="errors feed the internal model")
    ax.set_xlabel("cycle")
    ax.set_ylabel("via-point error [rad]")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("RC: via-point error per cycle (every seed)")
    return _save(fig, path)


def _edges(centres: Sequence[float]) -> np.ndarray:
    c = np.asarray(centres, dtype=float)
    if c.size == 1:
        return np.array([c[0] - 0.5, c[0] + 0.5])
    mid = (c[1:] + c[:-1]) / 2
    return np.concatenate([[2 * c[0] - mid[0]], mid, [2 * c[-1] - mid[-1]]])
