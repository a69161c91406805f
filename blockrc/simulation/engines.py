"""Continuous-time engines: integrate one interval between events.

Both engines integrate ``xc`` over ``[ta, tb]`` with the held outputs, history,
parameters and inputs fixed, and return the state and all signals at the
interval's Chebyshev-Lobatto nodes.

* :class:`CompiledEngine` -- CVODES (through CasADi) on the fused expression
  graph; no Python runs per integrator step.
* :class:`InterpretedEngine` -- scipy ``solve_ivp`` with a Python right-hand side
  evaluating block by block.
"""

from __future__ import annotations

from typing import Any, Callable

import casadi as ca
import numpy as np
from scipy.integrate import solve_ivp

from ..errors import SolverError
from ..framework.layout import Layout
from .codegen import compile_functions
from .evaluation import FusedSystem, NumericSystem
from .history import unit_nodes
from .options import SimulationOptions

Interval = tuple[np.ndarray, np.ndarray, np.ndarray]  # times (K,), xc (K, nx), signals (K, n_sig)


class CompiledEngine:
    """Integrates the fused system with CVODES on a normalised time grid."""

    name = "compiled"

    def __init__(self, fused: FusedSystem, layout: Layout, options: SimulationOptions) -> None:
        self.layout = layout
        self.options = options
        self.fused = fused
        k = options.nodes
        self.nodes = unit_nodes(k)
        self._events: dict[frozenset[int], ca.Function] = {}
        self._maps: dict[int, ca.Function] = {}
        self._stem = "blockrc_" + "".join(c if c.isalnum() else "_" for c in fused.flat.diagram.name)[:40]
        signals_map = fused.signals_fn.map(k)
        self.integrator = None
        method = (options.method or "bdf").lower()
        if method not in ("bdf", "adams", "rk4"):
            raise SolverError("unknown compiled integration method", expected="'bdf', 'adams' or 'rk4'", found=method)
        rest = ca.vertcat(fused.held, fused.hist, fused.p, fused.ext)
        tau, ta, h = ca.SX.sym("tau"), ca.SX.sym("ta"), ca.SX.sym("h")
        par = ca.vertcat(ta, h, rest)
        xdot = fused.ode_fn(ta + h * tau, fused.xc, fused.held, fused.hist, fused.p, fused.ext)
        rhs = ca.Function("blockrc_rhs", [tau, fused.xc, par], [h * xdot], ["t", "x", "p"], ["ode"])
        if options.jit and method != "rk4":  # rk4 runs compile their own whole-run function
            rhs, _, signals_map = compile_functions([rhs, rhs.jacobian(), signals_map], self._stem)
        self.signals_map = signals_map
        if layout.nx and method != "rk4":  # rk4 runs are unrolled (blockrc.simulation.unrolled)
            opts: dict[str, Any] = {
                "reltol": options.rtol,
                "abstol": options.atol,
                "max_num_steps": options.max_steps,
                "linear_multistep_method": method,
                "nonlinear_solver_iteration": "newton" if method == "bdf" else "functional",
            }
            x, p, t = ca.MX.sym("x", layout.nx), ca.MX.sym("p", par.shape[0]), ca.MX.sym("t")
            dae = {"x": x, "p": p, "t": t, "ode": rhs(t, x, p)}
            self.integrator = ca.integrator("blockrc_interval", "cvodes", dae, 0.0, self.nodes[1:], opts)

    def integrate_batch(
        self, ta: float, tb: float, xc0: np.ndarray, held: np.ndarray, hist: np.ndarray, p: np.ndarray, ext: np.ndarray
    ) -> list[Interval]:
        """:meth:`integrate` for ``n`` runs at once: arguments stacked as columns.

        One call of the integrator mapped over the runs; each run is integrated
        exactly as alone (same steps, same numbers).
        """
        n = xc0.shape[1]
        times = ta + (tb - ta) * self.nodes
        times[-1] = tb
        if self.integrator is not None and tb > ta:
            if n not in self._maps:
                self._maps[n] = self.integrator.map(n)
            par = np.vstack((np.tile([[ta], [tb - ta]], (1, n)), held, hist, p, ext))
            try:
                xf = np.asarray(self._maps[n](x0=xc0, p=par)["xf"])
            except RuntimeError as exc:
                raise SolverError(
                    "the integrator (CVODES) failed to advance in a batch",
                    time=f"in [{ta!r}, {tb!r}] s", found=str(exc).splitlines()[-1][:200],
                    hint="run the cells one by one to find the failing one",
                ) from exc
            k = len(self.nodes) - 1
            states = [np.column_stack([xc0[:, i], xf[:, i * k : (i + 1) * k]]).T for i in range(n)]
        else:
            states = [np.tile(xc0[:, i], (len(times), 1)) for i in range(n)]
        out = []
        for i, xs in enumerate(states):
            sig = np.asarray(self.signals_map(times[None, :], xs.T, held[:, i], hist[:, i], p[:, i], ext[:, i])).T
            out.append((times.copy(), xs, sig))
        return out

    def event_function(self, hitting: frozenset[int]) -> ca.Function:
        """:meth:`FusedSystem.event_fn`, compiled to C when ``jit`` is on."""
        if hitting not in self._events:
            fn = self.fused.event_fn(hitting)
            if self.options.jit:
                (fn,) = compile_functions([fn], f"{self._stem}_event")
            self._events[hitting] = fn
        return self._events[hitting]

    def integrate(
        self, ta: float, tb: float, xc0: np.ndarray, held: np.ndarray, hist: np.ndarray, p: np.ndarray, ext: np.ndarray
    ) -> Interval:
        times = ta + (tb - ta) * self.nodes
        times[-1] = tb
        if self.integrator is not None and tb > ta:
            par = np.concatenate(([ta, tb - ta], held, hist, p, ext))
            try:
                out = self.integrator(x0=xc0, p=par)
            except RuntimeError as exc:
                raise SolverError(
                    "the integrator (CVODES) failed to advance",
                    time=f"in [{ta!r}, {tb!r}] s",
                    found=str(exc).splitlines()[-1][:200],
                    hint="loosen rtol/atol, shorten max_interval_s, or try method='adams' / path='interpreted'",
                ) from exc
            xs = np.column_stack([xc0, np.asarray(out["xf"])]).T
        else:
            xs = np.tile(xc0, (len(times), 1))
        sig = np.asarray(self.signals_map(times[None, :], xs.T, held, hist, p, ext)).T
        return times, xs, sig


class InterpretedEngine:
    """Integrates with scipy's ``solve_ivp`` and a block-by-block Python RHS."""

    name = "interpreted"

    def __init__(self, numeric: NumericSystem, layout: Layout, options: SimulationOptions) -> None:
        self.numeric = numeric
        self.layout = layout
        self.options = options
        self.nodes = unit_nodes(options.nodes)

    def integrate(
        self, ta: float, tb: float, xc0: np.ndarray, held: np.ndarray, hist: np.ndarray, p: np.ndarray, ext: np.ndarray,
        xd: list[np.ndarray] | None = None,
    ) -> Interval:
        num = self.numeric
        xd = xd if xd is not None else [np.zeros(0)] * len(num.leaves)
        times = ta + (tb - ta) * self.nodes
        times[-1] = tb

        def signals(t: float, x: np.ndarray) -> np.ndarray:
            return num.signals(t, x, xd, held, hist, p, ext)

        if self.layout.nx and tb > ta:
            fun: Callable[[float, np.ndarray], np.ndarray] = lambda t, x: num.derivatives(t, x, xd, signals(t, x), hist, p)
            sol = solve_ivp(
                fun, (ta, tb), xc0, method=self.options.method or "DOP853", t_eval=times,
                rtol=self.options.rtol, atol=self.options.atol,
            )
            if sol.status != 0:
                raise SolverError(
                    "the integrator (solve_ivp) failed to advance",
                    time=f"in [{ta!r}, {tb!r}] s",
                    found=sol.message,
                    hint="loosen rtol/atol, shorten max_interval_s, or try another method",
                )
            xs = sol.y.T
        else:
            xs = np.tile(xc0, (len(times), 1))
        sig = np.array([signals(t, x) for t, x in zip(times, xs)])
        return times, xs, sig
