"""Continuous-time engines: integrate one interval between events.

Both engines integrate ``xc`` over ``[ta, tb]`` with everything else fixed (an
:class:`IntervalData`: discrete state, held outputs, history, parameters, inputs,
run resources) and return the state and all signals at the interval's
Chebyshev-Lobatto nodes. For state events they also give the guard values at
given points and the state at one instant (used to locate a crossing), and they
apply event actions.

* :class:`CompiledEngine` -- CVODES (through CasADi) on the fused expression
  graph; no Python runs per integrator step.
* :class:`InterpretedEngine` -- scipy ``solve_ivp`` with a Python right-hand side
  evaluating block by block.
"""

from __future__ import annotations

from typing import Any, NamedTuple, Optional, Sequence

import casadi as ca
import numpy as np
from scipy.integrate import solve_ivp

from ..errors import SolverError
from ..framework.layout import Layout
from .codegen import compile_functions
from .evaluation import FusedSystem, NumericSystem, OpaqueHit
from .fast_call import BufferedFunction
from .history import unit_nodes
from .options import SimulationOptions

Interval = tuple[np.ndarray, np.ndarray, np.ndarray]  # times (K,), xc (K, nx), signals (K, n_sig)


class IntervalData(NamedTuple):
    """What stays fixed while the continuous state is integrated over an interval."""

    xd: np.ndarray
    held: np.ndarray
    hist: np.ndarray
    p: np.ndarray
    ext: np.ndarray
    res: Optional[Sequence[Any]] = None


def delayed_columns(layout: Layout) -> np.ndarray:
    """Signal columns read by delays (their history needs every node of an interval)."""
    flat = layout.flat
    cols: set[int] = set()
    for slot in layout.delays:
        sl = layout.signal[flat.leaves[slot.leaf].input_signals[slot.spec.port_index]]
        cols.update(range(sl.start, sl.stop))
    return np.array(sorted(cols), dtype=int)


def _grid(ta: float, tb: float, nodes: np.ndarray) -> np.ndarray:
    times = ta + (tb - ta) * nodes
    times[-1] = tb
    return np.minimum(np.maximum.accumulate(times), tb)  # sorted even when the interval is a few ulp long


class CompiledEngine:
    """Integrates the fused system with CVODES on a normalised time grid."""

    name = "compiled"

    def __init__(self, fused: FusedSystem, layout: Layout, options: SimulationOptions) -> None:
        self.layout = layout
        self.options = options
        self.fused = fused
        k = options.nodes
        self.nodes = unit_nodes(k)
        self._events: dict[Any, Any] = {}
        self._maps: dict[int, BufferedFunction] = {}
        self._stem = "blockrc_" + "".join(c if c.isalnum() else "_" for c in fused.flat.diagram.name)[:40]
        signals_map = fused.signals_fn.map(k)
        self.integrator = None
        self.point_integrator = None
        method = (options.method or "bdf").lower()
        if method not in ("bdf", "adams", "rk4"):
            raise SolverError("unknown compiled integration method", expected="'bdf', 'adams' or 'rk4'", found=method)
        rest = ca.vertcat(fused.xd, fused.held, fused.hist, fused.p, fused.ext)
        tau, ta, h = ca.SX.sym("tau"), ca.SX.sym("ta"), ca.SX.sym("h")
        par = ca.vertcat(ta, h, rest)
        xdot = fused.ode_fn(ta + h * tau, fused.xc, fused.xd, fused.held, fused.hist, fused.p, fused.ext)
        rhs = ca.Function("blockrc_rhs", [tau, fused.xc, par], [h * xdot], ["t", "x", "p"], ["ode"])
        self._event_fns: Optional[tuple[ca.Function, ca.Function, ca.Function]] = None
        self._witness_maps: dict[int, BufferedFunction] = {}
        self._point_maps: dict[int, BufferedFunction] = {}
        if options.jit and method != "rk4":  # rk4 runs compile their own whole-run function
            rhs, _, signals_map = compile_functions([rhs, rhs.jacobian(), signals_map], self._stem)
        self.signals_map = signals_map
        self._signals = BufferedFunction(signals_map)
        args = [fused.t, fused.xc, fused.xd, fused.held, fused.hist, fused.p, fused.ext]
        self._signals_at_ends = BufferedFunction(fused.signals_fn.map(2))
        self._signals_at_point = BufferedFunction(fused.signals_fn)
        #: Columns of the signals the delay history reads (needed at every node).
        self.delayed_columns = delayed_columns(layout)
        self._delayed: Optional[BufferedFunction] = None
        if self.delayed_columns.size:
            rows = fused.signals_fn(*args)[self.delayed_columns.tolist()]
            self._delayed = BufferedFunction(ca.Function("blockrc_delayed", args, [rows]).map(k))
        self._advance: Optional[BufferedFunction] = None
        self._advance_point: Optional[BufferedFunction] = None
        if layout.nx and method != "rk4":  # rk4 runs are unrolled (blockrc.simulation.unrolled)
            opts: dict[str, Any] = {
                "reltol": options.rtol,
                "abstol": options.atol,
                "max_num_steps": options.max_steps,
                "linear_multistep_method": method,
                "nonlinear_solver_iteration": "newton" if method == "bdf" else "functional",
                "show_eval_warnings": False,  # a blow-up is reported once, by the scheduler, not per evaluation
            }
            x, p, t = ca.MX.sym("x", layout.nx), ca.MX.sym("p", par.shape[0]), ca.MX.sym("t")
            dae = {"x": x, "p": p, "t": t, "ode": rhs(t, x, p)}
            self.integrator = ca.integrator("blockrc_interval", "cvodes", dae, 0.0, self.nodes[1:], opts)
            self._advance = BufferedFunction(self.integrator, ["xf"])
            if fused.has_events:
                self.point_integrator = ca.integrator("blockrc_point", "cvodes", dae, 0.0, [1.0], opts)
                self._advance_point = BufferedFunction(self.point_integrator, ["xf"])

    # ------------------------------------------------------------ integration
    def integrate(self, ta: float, tb: float, xc0: np.ndarray, data: IntervalData, ends_only: bool = False) -> Interval:
        """The interval's nodes, states and signals; with ``ends_only`` the signals
        are computed in full at the two ends only, and at the inner nodes only in
        the :attr:`delayed_columns` (the others are NaN there)."""
        times = _grid(ta, tb, self.nodes)
        if self._advance is not None and tb > ta:
            par = np.concatenate(([ta, tb - ta], data.xd, data.held, data.hist, data.p, data.ext))
            try:
                (xf,) = self._advance(x0=xc0, p=par)
            except RuntimeError as exc:
                raise SolverError(
                    "the integrator (CVODES) failed to advance",
                    time=f"in [{ta!r}, {tb!r}] s",
                    found=str(exc).splitlines()[-1][:200],
                    hint="loosen rtol/atol, shorten max_interval_s, or try method='adams' / path='interpreted'",
                ) from exc
            xs = np.column_stack([xc0, xf]).T
        else:
            xs = np.tile(xc0, (len(times), 1))
        rest = (data.xd, data.held, data.hist, data.p, data.ext)
        if not ends_only:
            (sig,) = self._signals(times, xs.T, *rest)
            return times, xs, sig.T
        (ends,) = self._signals_at_ends(times[[0, -1]], xs[[0, -1]].T, *rest)
        sig = np.full((len(times), ends.shape[0]), np.nan)
        sig[[0, -1]] = ends.T
        if self._delayed is not None:
            (inner,) = self._delayed(times, xs.T, *rest)
            sig[:, self.delayed_columns] = inner.T
        return times, xs, sig

    def signals_at(self, t: float, x: np.ndarray, data: IntervalData) -> np.ndarray:
        """Every signal at ``t`` for the continuous state ``x``."""
        (sig,) = self._signals_at_point(t, x, data.xd, data.held, data.hist, data.p, data.ext)
        return sig

    def signals_at_points(
        self, times: np.ndarray, xs: np.ndarray, xds: np.ndarray, helds: np.ndarray, data: IntervalData,
    ) -> np.ndarray:
        """Every signal at each of several points (rows: the times, continuous and
        discrete states and held outputs), in one call; the history, parameters and
        inputs of ``data``."""
        n = len(times)
        fn = self._point_maps.get(n)
        if fn is None:
            # the history, parameters and external inputs are shared by the points (not mapped)
            mapped = self.fused.signals_fn.map(n, [False] * 4 + [True] * 3, [False])
            fn = self._point_maps[n] = BufferedFunction(mapped)
        (sig,) = fn(times, xs.T, xds.T, helds.T, data.hist, data.p, data.ext)
        return sig.T

    def integrator_stats(self) -> dict[str, Any]:
        """CVODES statistics of the last interval integrated in this thread (``nsteps``, ...)."""
        if self._advance is None:
            raise SolverError("this run has no integrator", hint="the diagram has no continuous state")
        return self._advance.stats()

    def state_at(self, ta: float, tb: float, xc0: np.ndarray, data: IntervalData) -> np.ndarray:
        """The continuous state at ``tb``, integrated from ``xc0`` at ``ta``."""
        if self._advance_point is None or tb <= ta:
            return xc0.copy()
        par = np.concatenate(([ta, tb - ta], data.xd, data.held, data.hist, data.p, data.ext))
        try:
            (xf,) = self._advance_point(x0=xc0, p=par)
        except RuntimeError as exc:
            raise SolverError(
                "the integrator (CVODES) failed while locating an event", time=f"in [{ta!r}, {tb!r}] s",
                found=str(exc).splitlines()[-1][:200],
            ) from exc
        return xf.reshape(-1)

    def flow(self, ta: float, tb: float, xc0: np.ndarray, data: IntervalData) -> Any:
        """``t -> x(t)`` on ``[ta, tb]`` from ``xc0`` at ``ta`` (one integration per call)."""
        return lambda t: self.state_at(ta, t, xc0, data)

    def integrate_batch(
        self, ta: float, tb: float, xc0: np.ndarray, xd: np.ndarray, held: np.ndarray, hist: np.ndarray,
        p: np.ndarray, ext: np.ndarray,
    ) -> list[Interval]:
        """:meth:`integrate` for ``n`` runs at once: arguments stacked as columns.

        One call of the integrator mapped over the runs; each run is integrated
        exactly as alone (same steps, same numbers).
        """
        n = xc0.shape[1]
        times = _grid(ta, tb, self.nodes)
        if self.integrator is not None and tb > ta:
            if n not in self._maps:
                self._maps[n] = BufferedFunction(self.integrator.map(n), ["xf"])
            par = np.vstack((np.tile([[ta], [tb - ta]], (1, n)), xd, held, hist, p, ext))
            try:
                (xf,) = self._maps[n](x0=xc0, p=par)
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
            (sig,) = self._signals(times, xs.T, xd[:, i], held[:, i], hist[:, i], p[:, i], ext[:, i])
            out.append((times.copy(), xs, sig.T))
        return out

    # ------------------------------------------------------------ events
    def event_function(self, hitting: frozenset[int]) -> BufferedFunction:
        """:meth:`FusedSystem.event_fn`, compiled to C when ``jit`` is on."""
        if hitting not in self._events:
            fn = self.fused.event_fn(hitting)
            if self.options.jit:
                (fn,) = compile_functions([fn], f"{self._stem}_event")
            self._events[hitting] = BufferedFunction(fn)
        return self._events[hitting]

    def opaque_hit_function(self, hitting: frozenset[int]) -> Optional[tuple[OpaqueHit, list[int]]]:
        """:meth:`FusedSystem.opaque_hit_fn` with its functions ready to call (compiled
        when ``jit`` is on), and the non-symbolic leaves to update after it; None
        where it does not apply."""
        key = ("opaque", hitting)
        if key not in self._events:
            made = self.fused.opaque_hit_fn(hitting)
            if made is None:
                self._events[key] = None
            else:
                fns = [made.hit] + ([made.inputs] if made.inputs is not None else [])
                if self.options.jit:
                    fns = compile_functions(fns, f"{self._stem}_hit")
                ready = made._replace(hit=BufferedFunction(fns[0]),
                                      inputs=BufferedFunction(fns[1]) if len(fns) > 1 else None)
                flat = self.fused.flat
                leaves = [leaf.index for leaf in flat.leaves if leaf.is_periodic and leaf.rate in hitting
                          and not leaf.block.symbolic and leaf.block.update_callback is not None]
                self._events[key] = (ready, leaves)
        return self._events[key]

    def _state_event_fns(self) -> tuple[ca.Function, BufferedFunction, BufferedFunction]:
        if self._event_fns is None:
            fns = self.fused.event_functions()
            if self.options.jit:
                fns = tuple(compile_functions(list(fns), f"{self._stem}_witness"))
            self._event_fns = (fns[0], BufferedFunction(fns[1]), BufferedFunction(fns[2]))
        return self._event_fns

    def witness(
        self, times: np.ndarray, xs: np.ndarray, data: IntervalData, with_rate: bool = True
    ) -> tuple[np.ndarray, np.ndarray]:
        """Guard values and their rates at ``times`` (rows: points)."""
        fn = self._state_event_fns()[0]
        n = len(times)
        mapped = self._witness_maps.get(n)
        if mapped is None:
            mapped = self._witness_maps[n] = BufferedFunction(fn.map(n) if n > 1 else fn)
        g, rate = mapped(np.asarray(times, dtype=float), xs.T, data.xd, data.held, data.hist, data.p, data.ext)
        return g.T.reshape(n, -1), rate.T.reshape(n, -1)

    def apply_actions(
        self, t: float, xc: np.ndarray, data: IntervalData, fired: np.ndarray, timed: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Signals just before the event and the states after it: ``(signals, xc, xd)``."""
        fn = self._state_event_fns()[1]
        sig, new_xc, new_xd = fn(t, xc, data.xd, data.held, data.hist, data.p, data.ext, fired.astype(float), timed.astype(float))
        return sig.reshape(-1), new_xc.reshape(-1), new_xd.reshape(-1)

    def next_times(self, t: float, xc: np.ndarray, data: IntervalData) -> np.ndarray:
        """The instant every time event announces."""
        fn = self._state_event_fns()[2]
        (times,) = fn(t, xc, data.xd, data.held, data.hist, data.p, data.ext)
        return times.reshape(-1)


class InterpretedEngine:
    """Integrates with scipy's ``solve_ivp`` and a block-by-block Python RHS."""

    name = "interpreted"

    def __init__(self, numeric: NumericSystem, layout: Layout, options: SimulationOptions) -> None:
        self.numeric = numeric
        self.layout = layout
        self.options = options
        self.nodes = unit_nodes(options.nodes)
        self.delayed_columns = delayed_columns(layout)
        #: A bound on right-hand-side evaluations per solve (None: no bound).
        self.max_evaluations: Optional[int] = None

    def _xd_list(self, xd: np.ndarray) -> list[np.ndarray]:
        return [xd[sl] for sl in self.layout.xd]

    def _solve(self, ta: float, tb: float, xc0: np.ndarray, data: IntervalData, t_eval: Optional[np.ndarray]) -> Any:
        num = self.numeric
        xd = self._xd_list(data.xd)

        calls = [0]
        limit = self.max_evaluations

        def fun(t: float, x: np.ndarray) -> np.ndarray:
            calls[0] += 1
            if limit is not None and calls[0] > limit:
                raise SolverError("the integrator (solve_ivp) took too many steps", time=f"at t = {t!r} s",
                                  expected=f"at most {limit} evaluations")
            sig = num.signals(t, x, xd, data.held, data.hist, data.p, data.ext, res=data.res)
            return num.derivatives(t, x, xd, sig, data.hist, data.p, data.res)

        sol = solve_ivp(
            fun, (ta, tb), xc0, method=self.options.method or "DOP853", t_eval=t_eval,
            rtol=self.options.rtol, atol=self.options.atol,
        )
        if sol.status != 0:
            raise SolverError(
                "the integrator (solve_ivp) failed to advance",
                time=f"in [{ta!r}, {tb!r}] s",
                found=sol.message,
                hint="loosen rtol/atol, shorten max_interval_s, or try another method",
            )
        return sol

    def signals_at(self, t: float, x: np.ndarray, data: IntervalData) -> np.ndarray:
        return self.numeric.signals(t, x, self._xd_list(data.xd), data.held, data.hist, data.p, data.ext, res=data.res)

    def signals_at_points(
        self, times: np.ndarray, xs: np.ndarray, xds: np.ndarray, helds: np.ndarray, data: IntervalData,
    ) -> np.ndarray:
        """Every signal at each of several points (see :meth:`CompiledEngine.signals_at_points`)."""
        return np.array([
            self.signals_at(t, x, IntervalData(xd, held, data.hist, data.p, data.ext, data.res))
            for t, x, xd, held in zip(times, xs, xds, helds)
        ]).reshape(len(times), -1)

    def integrate(self, ta: float, tb: float, xc0: np.ndarray, data: IntervalData, ends_only: bool = False) -> Interval:
        """The interval's nodes, states and signals (at every node: ``ends_only``
        changes what is recorded, not what is computed here)."""
        times = _grid(ta, tb, self.nodes)
        if self.layout.nx and tb > ta:
            if np.all(np.diff(times) > 0):
                xs = self._solve(ta, tb, xc0, data, times).y.T
            else:  # an interval a few ulp long: solve_ivp wants strictly increasing output times
                xs = np.tile(self._solve(ta, tb, xc0, data, None).y[:, -1], (len(times), 1))
                xs[0] = xc0
        else:
            xs = np.tile(xc0, (len(times), 1))
        sig = np.array([self.signals_at(t, x, data) for t, x in zip(times, xs)])
        return times, xs, sig

    def state_at(self, ta: float, tb: float, xc0: np.ndarray, data: IntervalData) -> np.ndarray:
        """The continuous state at ``tb``, integrated from ``xc0`` at ``ta``."""
        if not self.layout.nx or tb <= ta:
            return xc0.copy()
        return self._solve(ta, tb, xc0, data, np.array([tb])).y[:, -1]

    def flow(self, ta: float, tb: float, xc0: np.ndarray, data: IntervalData) -> Any:
        """``t -> x(t)`` on ``[ta, tb]``: one solve with dense output, evaluated anywhere in it."""
        if not self.layout.nx or tb <= ta:
            return lambda t: xc0.copy()
        num = self.numeric
        xd = self._xd_list(data.xd)

        def fun(t: float, x: np.ndarray) -> np.ndarray:
            sig = num.signals(t, x, xd, data.held, data.hist, data.p, data.ext, res=data.res)
            return num.derivatives(t, x, xd, sig, data.hist, data.p, data.res)

        sol = solve_ivp(fun, (ta, tb), xc0, method=self.options.method or "DOP853", dense_output=True,
                        rtol=self.options.rtol, atol=self.options.atol)
        if sol.status != 0:
            raise SolverError("the integrator (solve_ivp) failed while locating an event", time=f"in [{ta!r}, {tb!r}] s",
                              found=sol.message)
        return lambda t: sol.sol(t).reshape(-1)

    def witness(
        self, times: np.ndarray, xs: np.ndarray, data: IntervalData, with_rate: bool = True
    ) -> tuple[np.ndarray, np.ndarray]:
        """Guard values and their rates at ``times`` (rate by a forward difference
        along the flow; zeros unless ``with_rate``)."""
        num = self.numeric
        xd = self._xd_list(data.xd)
        g = np.empty((len(times), self.layout.n_witness))
        rate = np.empty_like(g)
        for i, (t, x) in enumerate(zip(times, xs)):
            sig = self.signals_at(t, x, data)
            g[i] = num.witness_values(t, x, xd, sig, data.hist, data.p, data.res)
            if not with_rate:
                rate[i] = 0.0
                continue
            f = num.derivatives(t, x, xd, sig, data.hist, data.p, data.res) if self.layout.nx else np.zeros(0)
            dt = 1e-7 * max(1.0, abs(t))
            x2 = x + dt * f
            sig2 = self.signals_at(t + dt, x2, data)
            rate[i] = (num.witness_values(t + dt, x2, xd, sig2, data.hist, data.p, data.res) - g[i]) / dt
        return g, rate

    def apply_actions(
        self, t: float, xc: np.ndarray, data: IntervalData, fired: np.ndarray, timed: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Signals just before the event and the states after it: ``(signals, xc, xd)``."""
        num = self.numeric
        xd = self._xd_list(data.xd)
        sig = self.signals_at(t, xc, data)
        new_xc, new_xd = num.apply_actions(t, xc, xd, sig, data.hist, data.p, fired, timed, data.res)
        xdv = np.concatenate([np.asarray(v, float).reshape(-1) for v in new_xd]) if new_xd else np.zeros(0)
        return sig, new_xc, xdv

    def next_times(self, t: float, xc: np.ndarray, data: IntervalData) -> np.ndarray:
        """The instant every time event announces."""
        return self.numeric.next_times(t, xc, self._xd_list(data.xd), data.p, data.res)


__all__ = ["CompiledEngine", "InterpretedEngine", "IntervalData", "Interval"]
