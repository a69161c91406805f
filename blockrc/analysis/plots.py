"""Figures of the stability analysis (matplotlib).

Each function returns a :class:`matplotlib.figure.Figure`; callers save it or
embed it (:mod:`blockrc.cli.report`). The figures are made without pyplot, so
importing this module or drawing a figure changes no backend and opens no
window (only :func:`bode_figure` draws through pyplot, on which python-control's
Bode plot relies); the command that writes them headless selects the backend.
"""

from __future__ import annotations

from typing import Any, Iterable, Optional, Sequence, Union

import numpy as np
from matplotlib.figure import Figure

from .loop_function import LoopFunction

#: Frequency points per Nyquist curve.
CURVE_POINTS = 1201


def nyquist_figure(loops: Iterable[LoopFunction], title: str = r"Nyquist plot of $L(e^{j\omega T})$") -> Figure:
    """Nyquist curves of ``L`` over ``omega in [-pi/T, pi/T]``, zoomed on where they lie.

    ``L`` is real on the unit circle for the symmetric FIRs of eq. (3), so every
    curve is a segment of the real axis. Left: the Nyquist plane zoomed on the
    segments, with the boundary of the disk ``|z - 1| < 1`` (condition 13) and its
    ends 0 and 2; each curve is drawn in its own lane just above the axis (its
    height is only for telling them apart: all values are real). Middle: ``L``
    against ``omega T`` with the band ``0 < L < 2`` of (13). Right: ``|L - 1|`` on a
    log scale (the distance from the disk's centre). Values from python-control
    (:meth:`LoopFunction.python_control_response`).
    """
    loops = list(loops)
    fig = Figure(figsize=(14, 4.6))
    ax, ax_l, ax_err = fig.subplots(1, 3, gridspec_kw={"width_ratios": [1.2, 1, 1]})
    curves = []
    for loop in loops:
        T = loop.knot_span_s
        omega = np.linspace(-np.pi / T, np.pi / T, CURVE_POINTS)
        curves.append((loop, omega, loop.python_control_response(omega)))
    reals = np.concatenate([v.real for _, _, v in curves])
    lo, hi = min(float(reals.min()), 1.0), max(float(reals.max()), 1.0)
    pad = 0.08 * max(hi - lo, 0.2)
    lane = (hi - lo + 2 * pad) / (2.5 * max(len(curves), 1))
    ax.axvspan(0, 2, color="#d8ecd8", alpha=0.6, lw=0, label="inside the disk |z − 1| < 1: 0 < L < 2")
    for x in (0.0, 2.0):
        ax.axvline(x, color="#3a7d3a", lw=1.0, ls="--")
    ax.axvline(1.0, color="k", lw=0.6, ls=":")
    labels = []
    for i, (loop, omega, values) in enumerate(curves):
        label = f"d={loop.degree}, {loop.label}, Kp={loop.kp:g}"
        labels.append(label)
        y = float(i)
        line, = ax.plot(values.real, np.full(values.size, y), lw=5, alpha=0.85, solid_capstyle="butt", label=label)
        mid = values.size // 2
        ax.plot(values.real[mid], y, "o", color=line.get_color(), ms=6, mfc="white", mew=1.5)  # omega = 0
        ax.plot(values.real[0], y, "s", color="k", ms=4)  # omega = pi / T
        half = omega >= 0
        ax_l.plot(omega[half] * loop.knot_span_s, values.real[half], color=line.get_color())
        distance = np.abs(values[half] - 1.0)
        ax_err.semilogy(omega[half] * loop.knot_span_s, np.maximum(distance, 1e-17), color=line.get_color())
    ax.set_xlim(lo - pad, hi + pad)
    ax.set_ylim(-0.7, len(curves) - 0.3)
    ax.set_yticks(range(len(curves)), labels, fontsize=8)
    ax.invert_yaxis()
    ax.set_xlabel("Re L  (Im L = 0 on the whole circle: one row per curve)")
    ax.set_title(title + "\nthe real segment each curve covers (o: ω = 0, ■: ω = π/T)", fontsize=10)
    ax.grid(True, axis="x", alpha=0.3)
    ax_l.axhspan(0, 2, color="#d8ecd8", alpha=0.6, lw=0)
    ax_l.axhline(1.0, color="k", lw=0.6, ls=":")
    ax_l.set_xlim(0, np.pi)
    ax_l.set_ylim(lo - pad, hi + pad)
    ax_l.set_xlabel("ω T [rad]")
    ax_l.set_ylabel("L (real); shaded: 0 < L < 2, (13) holds")
    ax_l.set_title("L along the unit circle", fontsize=10)
    ax_l.grid(True, alpha=0.3)
    ax_err.axhline(1.0, color="r", lw=1, ls="--", label="bound of (13)")
    ax_err.set_xlabel("ω T [rad]")
    ax_err.set_ylabel("|L − 1|")
    ax_err.set_xlim(0, np.pi)
    ax_err.set_title("distance from the disk's centre", fontsize=10)
    ax_err.grid(True, which="both", alpha=0.3)
    ax_err.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    return fig


def bode_figure(system: Any, title: str) -> Figure:
    """python-control's Bode plot of ``system`` (any number of inputs and outputs) in one figure."""
    import control
    import matplotlib.pyplot as plt

    n = max(system.ninputs, system.noutputs)
    fig = plt.figure(figsize=(5 + 2.5 * min(n, 3), 3 + 2.2 * min(system.noutputs, 3)))
    omega = _frequencies(system)
    control.bode_plot(control.frequency_response(system, omega), title=title)
    for ax in fig.axes:
        ax.title.set_fontsize(8)
    fig.tight_layout()
    return fig


def loop_nyquist_figure(system: Any, critical_point: Optional[float] = -1.0, window: float = 4.0) -> Figure:
    """Nyquist curves of the diagonal channels of ``system``, zoomed on the critical point.

    The frequency response comes from python-control on a grid up to the Nyquist
    frequency (discrete) or over six decades (continuous), and its mirror for
    negative frequencies. The view is the square of half-width ``window`` around
    the origin (or less, when the curves are smaller); parts of a curve outside it
    (poles on the unit circle, e.g. an internal model's harmonics) are clipped and
    the title says so.
    """
    import control

    omega = _frequencies(system)
    n = min(system.ninputs, system.noutputs)
    fig = Figure(figsize=(5.2 * n, 5))
    axes = fig.subplots(1, n, squeeze=False)
    for k, ax in enumerate(axes[0]):
        values = np.ravel(control.frequency_response(system[k, k], omega).complex)
        finite = np.isfinite(values)
        extent = float(np.max(np.abs(values[finite]))) if finite.any() else 1.0
        half = min(window, max(1.5, 1.1 * extent))
        line, = ax.plot(values.real, values.imag, lw=1.4, label="ω > 0")
        ax.plot(values.real, -values.imag, lw=1.0, ls="--", color=line.get_color(), label="ω < 0")
        if critical_point is not None:
            ax.plot([critical_point], [0], "r+", ms=14, mew=2, label=f"critical point {critical_point:g}")
        phi = np.linspace(0, 2 * np.pi, 400)
        ax.plot(np.cos(phi), np.sin(phi), color="0.6", lw=0.6, label="unit circle")
        ax.set_xlim(-half, half)
        ax.set_ylim(-half, half)
        ax.set_aspect("equal")
        ax.axhline(0, color="0.7", lw=0.5)
        ax.axvline(0, color="0.7", lw=0.5)
        clipped = extent > half
        name = f"{system.output_labels[k]} ← {system.input_labels[k]}"
        ax.set_title(name + (f"\n(|value| up to {extent:.3g}: clipped at ±{half:g})" if clipped else ""), fontsize=9)
        ax.set_xlabel("real")
        ax.set_ylabel("imaginary")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    return fig


def _frequencies(system: Any) -> np.ndarray:
    """Frequency grid [rad/s]: log-spaced up to pi / dt (discrete), or 1e-3..1e3 (continuous)."""
    if system.dt:
        top = np.pi / float(system.dt) * (1 - 1e-9)  # just below the Nyquist frequency
        return np.logspace(np.log10(top) - 3, np.log10(top), 2000)
    return np.logspace(-3, 3, 2000)


def decay_figure(curves: Sequence[tuple[str, Union[Sequence[float], np.ndarray], str]], title: str,
                 ylabel: str = "via-point error [rad]") -> Figure:
    """Per-cycle errors on a log scale; ``curves`` are ``(label, values, style)``,
    ``values[i]`` belonging to cycle ``i + 1`` (``nan`` where a curve has no value)."""
    fig = Figure(figsize=(7.5, 4.2))
    ax = fig.subplots()
    for label, values, style in curves:
        ax.semilogy(np.arange(1, len(values) + 1), np.asarray(values, dtype=float), style, label=label)
    ax.set_xlabel("cycle")
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def eigenvalue_figure(eigenvalues: np.ndarray, rho: float, title: str) -> Figure:
    """Eigenvalues of a lifted map in the complex plane with the circle of radius ``rho``."""
    fig = Figure(figsize=(4.6, 4.4))
    ax = fig.subplots()
    phi = np.linspace(0, 2 * np.pi, 300)
    ax.plot(np.cos(phi), np.sin(phi), color="0.5", lw=0.8, label="unit circle")
    ax.plot(rho * np.cos(phi), rho * np.sin(phi), "r--", lw=0.8, label=f"ρ = {rho:.4f}")
    ax.plot(eigenvalues.real, eigenvalues.imag, "k.", ms=5, label="eigenvalues")
    ax.set_aspect("equal")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig
