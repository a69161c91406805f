"""The case in PathSim: its blocks, a ``Wrapper`` (PathSim's discrete-time block) for the loop.

Diagram (PathSim ports are scalars; ``a[0:2]`` is a bundle of two)::

    arm (ODE, x = q, qd) [0:2] -> rc_loop (Wrapper, T: the repetitive loop) [0:9]
        -> generator (Function: the span's spline from the held window) <- time (Source)
    generator [0:6], arm [0:4] -> controller (Function: PD law + inverse dynamics) [0:2]
        -> arm (ODE: forward dynamics)
    arm [0:2] -> Scope(sampling_period = T / 8)

Solver: ``RKDP54`` (Dormand-Prince, PathSim's general-purpose adaptive explicit
solver) with ``tolerance_lte_rel = 1e-8``, ``tolerance_lte_abs = 1e-10``.  PathSim
shortens steps to land on scheduled events, so no step crosses a hit.

Differences from the case, reported in the table: PathSim's continuous ``Delay``
interpolates an adaptive buffer (its docs warn that this lowers the solver's
order) and starts from zero, with no given past; the generator's ZOH + 3 moving
averages in the periodic steady state therefore are one ``Function`` that
evaluates their exact output, the span's cubic, from the held control points.
The discrete loop (error, gate, delay, internal model, FIR) is one ``Wrapper``.
The Scope's sampling events (8 per span) also bound the step to T / 8.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..paper_rc import RcRun, arm_acceleration, initial_loop_state, loop_hit, pd_torque, spline_basis
from . import Prepared

NAME = "PathSim"


def build(run: RcRun, rtol: float, atol: float, points_per_span: int) -> tuple[Any, Any]:
    """The PathSim simulation and its scope."""
    from pathsim import Connection, Simulation
    from pathsim.blocks import ODE, Function, Scope, Source, Wrapper
    from pathsim.solvers import RKDP54

    T = run.T
    loop_state: dict[str, Any] = {"k": -1}

    def rc_loop(q1: float, q2: float) -> np.ndarray:
        # PathSim calls the wrapped function once per scheduled event, at t_k = k T, k = 0, 1, ...
        k = loop_state["k"] + 1
        if k == 0:  # a new run
            loop_state["x"], loop_state["window"] = initial_loop_state(run), run.initial_window().reshape(-1)
        loop_state["k"] = k
        loop_state["x"], p = loop_hit(run, loop_state["x"], k, (q1, q2))
        loop_state["window"] = np.concatenate([p, loop_state["window"][:6]])
        return np.concatenate([loop_state["window"], [k * T]])  # p_k .. p_{k-3}, t_k

    def generator(*u: float) -> np.ndarray:
        w = np.asarray(u[:8]).reshape(4, 2)
        t_k, t = u[8], u[9]
        b0, b1, b2 = spline_basis((t - t_k) / T)
        q = b0[0] * w[0] + b0[1] * w[1] + b0[2] * w[2] + b0[3] * w[3]
        qd = (b1[0] * w[0] + b1[1] * w[1] + b1[2] * w[2] + b1[3] * w[3]) / T
        qdd = (b2[0] * w[0] + b2[1] * w[1] + b2[2] * w[2] + b2[3] * w[3]) / (T * T)
        return np.concatenate([q, qd, qdd])

    def controller(*u: float) -> np.ndarray:
        return np.array(pd_torque(u[:4], u[4:10], run, math.cos, math.sin))

    def arm_ode(x: np.ndarray, u: np.ndarray, t: float) -> np.ndarray:
        a1, a2 = arm_acceleration(x, u, run, math.cos, math.sin)
        return np.array([x[2], x[3], a1, a2])

    wrapper = Wrapper(rc_loop, T=T, tau=0.0)
    gen = Function(generator)
    clock = Source(lambda t: t)
    ctrl = Function(controller)
    arm = ODE(arm_ode, run.initial_state())
    scope = Scope(sampling_period=T / points_per_span)
    blocks = [wrapper, gen, clock, ctrl, arm, scope]
    connections = [
        Connection(arm[0:2], wrapper[0:2], scope[0:2]),
        Connection(wrapper[0:9], gen[0:9]),
        Connection(clock, gen[9]),
        Connection(arm[0:4], ctrl[0:4]),
        Connection(gen[0:6], ctrl[4:10]),
        Connection(ctrl[0:2], arm[0:2]),
    ]
    sim = Simulation(blocks, connections, Solver=RKDP54, log=False,
                     tolerance_lte_rel=rtol, tolerance_lte_abs=atol)
    return sim, (scope, loop_state)


def prepare(run: RcRun, grid: np.ndarray, rtol: float = 1e-8, atol: float = 1e-10) -> Prepared:
    """Build the PathSim simulation (not timed); the timed call is ``sim.run(45, reset=True)``."""
    per_span = (grid.size - 1) // run.spans
    sim, (scope, loop_state) = build(run, rtol, atol, per_span)

    def timed():
        loop_state["k"] = -1
        sim.run(run.stop_time_s, reset=True)
        return scope.read()

    def q_on_grid(recorded: Any) -> np.ndarray:
        t, data = recorded
        t, data = np.asarray(t), np.asarray(data)
        idx = np.searchsorted(t, grid - 1e-9, side="left")
        idx = np.minimum(idx, t.size - 1)
        if np.max(np.abs(t[idx] - grid)) > 1e-9:
            raise RuntimeError(f"PathSim's scope missed grid points (max offset {np.max(np.abs(t[idx] - grid)):.3g} s)")
        return data[:2, idx].T

    return Prepared(timed, [
        f"RKDP54, tolerance_lte_rel={rtol:g}, tolerance_lte_abs={atol:g}; q recorded by a Scope at T/{per_span}",
        "the ZOH + 3 moving averages are one Function block (the span's cubic from the held control points): "
        "PathSim's continuous Delay interpolates and has no steady-state initial history",
        "the discrete loop is one Wrapper block at period T (PathSim's block for discrete-time code)",
    ], 0.0, q_on_grid)
