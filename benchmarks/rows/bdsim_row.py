"""The case in bdsim: its blocks, its clocked (sampled) block for the discrete loop.

Diagram::

    Clock(T) -> RcLoop (SampledBlock: the repetitive loop, state = its buffers)
    RcLoop -> generator (FUNCTION: the span's spline from the held window) <- TIME
    generator, arm state -> controller (FUNCTION: PD law + inverse dynamics) -> tau
    tau, arm state -> arm (FUNCTION: forward dynamics, xdot) -> INTEGRATOR (x, 4 states)
    INTEGRATOR -> RcLoop (q sampled at the ticks)

Solver: bdsim's default ``solve_ivp`` method RK45 with ``rtol = 1e-8``,
``atol = 1e-10``; bdsim integrates between clock ticks, so no step crosses a hit.

Differences from the case, said in the table's notes: bdsim has no block for a
continuous moving average with a steady-state initial history (a transport delay
that starts from a given past), so the generator's ZOH + 3 moving averages are
written as one FUNCTION that evaluates their exact output, the span's cubic, from
the held control points.  bdsim's clocks do not tick at t = 0 (the first tick is
at T), so the loop's first hit (k = 0, which does not read q) is its initial state.
"""

from __future__ import annotations

import contextlib
import io
import math
from typing import Any

import numpy as np

from ..paper_rc import RcRun, arm_acceleration, initial_loop_state, loop_hit, pd_torque, spline_basis
from . import Prepared

NAME = "bdsim"


def _quiet_import():
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        import bdsim  # prints a line per missing optional toolbox
        from bdsim.components import SampledBlock
    return bdsim, SampledBlock


def _rc_loop_block(SampledBlock: type, run: RcRun) -> type:
    """A bdsim SampledBlock whose state is the window, t_k and the loop's buffers."""

    class RcLoop(SampledBlock):
        """Repetitive loop of Fig. 2: input q (2); output [p_k..p_{k-3}, t_k] (9)."""

        nin = 1
        nout = 1

        def __init__(self, clock: Any, **blockargs: Any) -> None:
            loop0, p0 = loop_hit(run, initial_loop_state(run), 0, np.zeros(2))  # hit 0 ignores q
            window = np.concatenate([p0, run.initial_window().reshape(-1)])
            super().__init__(clock=clock, nin=1, nout=1, x0=np.concatenate([window, [0.0], loop0]), **blockargs)

        def output(self, t: float, inputs: list[Any], x: np.ndarray) -> list[Any]:
            return [x[:9]]

        def next(self, t: float, inputs: list[Any], x: np.ndarray) -> np.ndarray:
            k = int(round(t / run.T))
            loop, p = loop_hit(run, x[9:], k, np.asarray(inputs[0])[:2])
            return np.concatenate([p, x[0:6], [k * run.T], loop])

    return RcLoop


def generator(held: np.ndarray, t: float, run: RcRun) -> np.ndarray:
    """``(q*, qd*, qdd*)`` from the held window and span start ``held[8]``."""
    T = run.T
    b0, b1, b2 = spline_basis((t - held[8]) / T)
    w = held[:8].reshape(4, 2)
    q = b0[0] * w[0] + b0[1] * w[1] + b0[2] * w[2] + b0[3] * w[3]
    qd = (b1[0] * w[0] + b1[1] * w[1] + b1[2] * w[2] + b1[3] * w[3]) / T
    qdd = (b2[0] * w[0] + b2[1] * w[1] + b2[2] * w[2] + b2[3] * w[3]) / (T * T)
    return np.concatenate([q, qd, qdd])


def build(run: RcRun, rtol: float, atol: float) -> tuple[Any, Any, Any]:
    """The bdsim simulator and compiled diagram."""
    bdsim, SampledBlock = _quiet_import()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        sim = bdsim.BDSim(animation=False, graphics=False, progress=False, quiet=True)
        bd = sim.blockdiagram()
    clock = bd.clock(run.T, unit="s")
    RcLoop = _rc_loop_block(SampledBlock, run)
    loop = RcLoop(clock, name="rc_loop")
    time_src = bd.TIME(name="time")
    gen = bd.FUNCTION(lambda held, t: generator(np.asarray(held), t, run), nin=2, name="generator")

    def controller(x: np.ndarray, ref: np.ndarray) -> np.ndarray:
        return np.array(pd_torque(x, ref, run, math.cos, math.sin))

    def arm_ode(x: np.ndarray, tau: np.ndarray) -> np.ndarray:
        a1, a2 = arm_acceleration(x, tau, run, math.cos, math.sin)
        return np.array([x[2], x[3], a1, a2])

    ctrl = bd.FUNCTION(controller, nin=2, name="controller")
    arm = bd.FUNCTION(arm_ode, nin=2, name="arm")
    integ = bd.INTEGRATOR(x0=run.initial_state(), name="arm_state")
    bd.connect(loop, gen[0])
    bd.connect(time_src, gen[1])
    bd.connect(integ, ctrl[0], arm[0], loop)
    bd.connect(gen, ctrl[1])
    bd.connect(ctrl, arm[1])
    bd.connect(arm, integ)
    with contextlib.redirect_stdout(io.StringIO()):
        bd.compile(verbose=False)
    return sim, bd, (rtol, atol)


def prepare(run: RcRun, grid: np.ndarray, rtol: float = 1e-8, atol: float = 1e-10) -> Prepared:
    """Build and compile the bdsim diagram (not timed); the timed call is ``sim.run``."""
    sim, bd, _ = build(run, rtol, atol)
    per_span = (grid.size - 1) // run.spans
    dt = run.T / per_span

    def timed():
        with contextlib.redirect_stdout(io.StringIO()):
            return sim.run(bd, run.stop_time_s, dt=dt, solver="RK45", solver_args={"rtol": rtol, "atol": atol})

    def q_on_grid(out: Any) -> np.ndarray:
        t, x = np.asarray(out.t), np.asarray(out.x)
        # t_eval grids of consecutive intervals share their end points: keep the last value at each instant
        idx = np.searchsorted(t, grid, side="right") - 1
        if np.max(np.abs(t[idx] - grid)) > 1e-9:
            raise RuntimeError("bdsim did not record the comparison grid")
        return x[idx, :2]

    return Prepared(timed, [
        f"RK45 (bdsim's default solve_ivp method), rtol={rtol:g}, atol={atol:g}, output dt=T/{per_span}",
        "the ZOH + 3 moving averages are one FUNCTION block (the span's cubic from the held control points): "
        "bdsim has no continuous delay / moving average with a steady-state initial history",
        "the discrete loop (error, gate, delay, internal model, FIR) is one user SampledBlock on a Clock(T); "
        "controller FUNCTION -> arm FUNCTION (forward dynamics) -> INTEGRATOR (4 states)",
    ], 0.0, q_on_grid)
