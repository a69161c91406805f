"""The compiled floor: the whole closed loop as one CasADi function, RK4, C at -O3.

One knot span is a CasADi function of (state, via-point now, via-point ahead,
gate) -> (state after the span, q at the span's grid points): the discrete loop
of :mod:`benchmarks.paper_rc` at the hit, then ``steps_per_span`` classic RK4
steps of the arm under the PD law with the span's spline.  ``mapaccum`` chains
the 90 spans into one function of the whole run, CasADi generates its C, gcc
compiles it with ``-O3`` and the timed call is one call of that shared library.
The state carries the arm (4), the spline window p_{k-1..k-3} (6), the
synchronising delay (3 x 2), the internal model (N x 2) and the FIR inputs
(2r x 2).
"""

from __future__ import annotations

import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import casadi as ca
import numpy as np

from ..paper_rc import RcRun, closed_loop_acceleration, initial_loop_state, spline_basis
from . import Prepared

NAME = "CasADi RK4 -> C (gcc -O3)"

#: RK4 steps per knot span (dt = T / 128 ~ 3.9 ms): the smallest power of two under the 1e-8 budget
#: (64 steps: 3.8e-8; 128: 2.3e-9; 256: 1.4e-10 against the rtol 1e-12 reference).
DEFAULT_STEPS_PER_SPAN = 128


def rk4_step(run: RcRun, dt: float, ds: float) -> ca.Function:
    """One classic RK4 step ``(x, s0, window) -> x(s0 + ds)`` of the arm on a span (SX).

    ``window`` is ``[p_k; p_{k-1}; p_{k-2}; p_{k-3}]`` (8 values), ``s`` the span's
    normalised time, ``dt = ds T`` the step [s].
    """
    s, x, w = ca.SX.sym("s"), ca.SX.sym("x", 4), ca.SX.sym("w", 8)
    b0, b1, b2 = spline_basis(s)
    T = run.T
    ref = [sum(b0[i] * w[2 * i + j] for i in range(4)) for j in range(2)]
    ref += [sum(b1[i] * w[2 * i + j] for i in range(4)) / T for j in range(2)]
    ref += [sum(b2[i] * w[2 * i + j] for i in range(4)) / (T * T) for j in range(2)]
    a1, a2 = closed_loop_acceleration([x[i] for i in range(4)], ref, run, ca.cos, ca.sin)
    f = ca.Function("f", [s, x, w], [ca.vertcat(x[2], x[3], a1, a2)])
    k1 = f(s, x, w)
    k2 = f(s + ds / 2, x + dt / 2 * k1, w)
    k3 = f(s + ds / 2, x + dt / 2 * k2, w)
    k4 = f(s + ds, x + dt * k3, w)
    return ca.Function("rk4", [x, s, w], [x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)])


def span_function(run: RcRun, steps_per_span: int, points_per_span: int) -> tuple[ca.Function, int]:
    """One knot span of the closed loop as a CasADi MX function, and the state size."""
    if steps_per_span % points_per_span:
        raise ValueError("steps_per_span must be a multiple of points_per_span")
    N, n_fir, n_delay = run.N, run.taps.size - 1, run.correction_delay
    sizes = [4, 6, 2 * n_delay, 2 * N, 2 * n_fir]
    n_state = sum(sizes)
    z = ca.MX.sym("z", n_state)
    via_now, via_ahead, gate = ca.MX.sym("via_now", 2), ca.MX.sym("via_ahead", 2), ca.MX.sym("gate")
    parts = ca.vertsplit(z, list(np.cumsum([0] + sizes)))
    x, win, dly, im, fir = parts

    def rows(v: ca.MX, n: int) -> list[ca.MX]:
        return [v[2 * i : 2 * i + 2] for i in range(n)]

    g_hist, c_hist, u_hist, w = rows(dly, n_delay), rows(im, N), rows(fir, n_fir), rows(win, 3)
    g = gate * run.kp * (via_now - x[0:2])
    c = g_hist[0] + c_hist[0]
    u = via_ahead + c
    inputs = u_hist + [u]  # u_{k-2r} .. u_k, oldest first
    p = 0
    for h_i, u_i in zip(run.taps[::-1], inputs):
        p = p + float(h_i) * u_i
    window = [p] + w  # p_k, p_{k-1}, p_{k-2}, p_{k-3}

    T, dt = run.T, run.T / steps_per_span
    step = rk4_step(run, dt, 1.0 / steps_per_span)
    every = steps_per_span // points_per_span
    chunk = step.mapaccum("chunk", every, [0], [0])  # ``every`` RK4 steps, a C loop
    w_all = ca.vertcat(*window)
    xs, samples = x, []
    for j in range(points_per_span):
        samples.append(xs[0:2])
        s0 = ca.DM(np.arange(j * every, (j + 1) * every)[None, :] / steps_per_span)
        xs = chunk(xs, s0, w_all)[:, -1]  # the window is broadcast over the steps
    z_next = ca.vertcat(xs, p, w[0], w[1], *g_hist[1:], g, *c_hist[1:], c, *u_hist[1:], u)
    span = ca.Function("span", [z, via_now, via_ahead, gate], [z_next, ca.horzcat(*samples)])
    return span, n_state


def span_inputs(run: RcRun) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-span inputs: via-point at the hit, via-point m + r ahead, learning gate."""
    k = np.arange(run.spans)
    return run.via[:, k % run.N], run.via[:, (k + run.advance) % run.N], (k >= run.k_on).astype(float)[None, :]


def initial_state(run: RcRun) -> np.ndarray:
    """The run's initial state vector: arm, window p_{-1..-3}, then the discrete loop's state."""
    return np.concatenate([run.initial_state(), run.initial_window().reshape(-1), initial_loop_state(run)])


def compile_run(run: RcRun, steps_per_span: int, points_per_span: int, folder: Path) -> tuple[ca.Function, float]:
    """Generate C for the whole run (mapaccum over the spans), compile with gcc -O3, load it."""
    if shutil.which("gcc") is None:
        raise RuntimeError("the compiled floor needs gcc (apt-get install gcc)")
    span, _ = span_function(run, steps_per_span, points_per_span)
    whole = span.mapaccum("rc_run", run.spans, [0], [0])
    start = time.perf_counter()
    folder.mkdir(parents=True, exist_ok=True)
    gen = ca.CodeGenerator("rc_run.c", {"with_header": False})
    gen.add(whole)
    gen.generate(str(folder) + "/")
    lib = folder / "rc_run.so"
    subprocess.run(["gcc", "-O3", "-march=native", "-fPIC", "-shared", str(folder / "rc_run.c"), "-o", str(lib), "-lm"],
                   check=True, capture_output=True)
    compiled = ca.external("rc_run", str(lib))
    return compiled, time.perf_counter() - start


def prepare(run: RcRun, grid: np.ndarray, steps_per_span: int = DEFAULT_STEPS_PER_SPAN) -> Prepared:
    """Build, generate and compile the floor (not timed); the timed call runs the .so once."""
    per_span = (grid.size - 1) // run.spans
    folder = Path(tempfile.mkdtemp(prefix="blockrc_floor_"))
    start = time.perf_counter()
    compiled, _ = compile_run(run, steps_per_span, per_span, folder)
    setup = time.perf_counter() - start
    z0 = initial_state(run)
    now, ahead, gate = span_inputs(run)
    # Numeric buffers once; the timed call is the compiled function only.
    fn = compiled

    def simulate():
        return fn(z0, now, ahead, gate)

    def q_on_grid(result) -> np.ndarray:
        z_all, q_all = result
        last = np.asarray(z_all)[0:2, -1]
        return np.vstack([np.asarray(q_all).T, last[None, :]])

    return Prepared(simulate, [f"fixed-step RK4, {steps_per_span} steps per knot span (dt = {run.T / steps_per_span:.3g} s), "
                               "C code by CasADi CodeGenerator, gcc -O3 -march=native"], setup, q_on_grid)
