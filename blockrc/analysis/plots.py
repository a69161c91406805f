"""Figures of the stability analysis (matplotlib, Agg backend).

Each function returns a :class:`matplotlib.figure.Figure`; callers save it or
embed it (:mod:`blockrc.cli.report`).
"""

from __future__ import annotations

from typing import Iterable, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from .loop_function import LoopFunction  # noqa: E402

#: Frequency points per Nyquist curve.
CURVE_POINTS = 1201


def nyquist_figure(loops: Iterable[LoopFunction], title: str = r"Nyquist plot of $L(e^{j\omega T})$") -> Figure:
    """Nyquist curves of ``L`` over ``omega in [-pi/T, pi/T]`` with the disk ``|z - 1| < 1``.

    Left: the whole disk (condition 13 asks the curve to stay inside it).
    Right: ``|L - 1|`` against ``omega T`` on a log scale (the distance from the
    disk's centre, which the left panel cannot resolve for large ``r``).
    ``L`` is real on the unit circle for the symmetric FIRs of eq. (3), so the
    curves lie on the real axis; they are computed with python-control
    (:meth:`LoopFunction.python_control_response`).
    """
    fig, (ax, ax_err) = plt.subplots(1, 2, figsize=(11, 4.6))
    phi = np.linspace(0, 2 * np.pi, 400)
    ax.fill(1 + np.cos(phi), np.sin(phi), color="#d8ecd8", label="|z − 1| < 1")
    ax.plot(1 + np.cos(phi), np.sin(phi), color="#3a7d3a", lw=1)
    ax.plot([1], [0], "k+", ms=10)
    for i, loop in enumerate(loops):
        T = loop.knot_span_s
        omega = np.linspace(-np.pi / T, np.pi / T, CURVE_POINTS)
        values = loop.python_control_response(omega)
        label = f"d={loop.degree}, {loop.label}, Kp={loop.kp:g}"
        line, = ax.plot(values.real, values.imag, lw=3 - 0.2 * i, label=label)
        ax.plot(values.real[[0, CURVE_POINTS // 2]], values.imag[[0, CURVE_POINTS // 2]], "o", color=line.get_color(), ms=4)
        half = omega >= 0
        distance = np.abs(values[half] - 1.0)
        ax_err.semilogy(omega[half] * T, np.maximum(distance, 1e-17), color=line.get_color(), label=label)
    ax.set_aspect("equal")
    ax.set_xlim(-0.2, 2.6)
    ax.set_ylim(-1.2, 1.2)
    ax.set_xlabel("Re L")
    ax.set_ylabel("Im L")
    ax.axhline(0, color="0.6", lw=0.5)
    ax.axvline(0, color="0.6", lw=0.5)
    ax.set_title(title)
    ax.legend(fontsize=7, loc="upper left")
    ax_err.axhline(1.0, color="r", lw=1, ls="--", label="bound of (13)")
    ax_err.set_xlabel("ω T [rad]")
    ax_err.set_ylabel("|L − 1|")
    ax_err.set_xlim(0, np.pi)
    ax_err.set_title("distance from the disk's centre")
    ax_err.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    return fig


def decay_figure(curves: Sequence[tuple[str, Sequence[float], str]], title: str,
                 ylabel: str = "via-point error [rad]") -> Figure:
    """Per-cycle errors on a log scale; ``curves`` are ``(label, values, style)``,
    ``values[i]`` belonging to cycle ``i + 1`` (``nan`` where a curve has no value)."""
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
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
    fig, ax = plt.subplots(figsize=(4.6, 4.4))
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
