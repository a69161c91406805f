"""Linearise a diagram at an operating point into python-control systems.

Two kinds of diagram are supported:

* **Continuous** (no periodic block, no delayed input): the fused CasADi graph
  of the diagram (:class:`~blockrc.simulation.evaluation.FusedSystem`) gives
  ``xdot = f(t, x, u)`` and every signal ``y = g(t, x, u)``; CasADi's exact
  Jacobians at ``(t0, x0, u0)`` give

  .. math::

      A = \\partial f / \\partial x, \\; B = \\partial f / \\partial u, \\;
      C = \\partial g / \\partial x, \\; D = \\partial g / \\partial u,

  a continuous ``control.StateSpace`` (``dt = 0``) whose inputs are the
  diagram's exported inputs and whose outputs are its exported outputs.
* **Discrete** (periodic blocks only, one rate or several): the state is the
  blocks' discrete state plus the held outputs of periodic blocks. One sample
  instant is the fused event function; the lifted map over the *hyperperiod*
  (the least common multiple of the periods) composes the events of every hit
  in ``[t0, t0 + hyperperiod)`` symbolically:

  .. math::

      z_{j+1} = A z_j + B u_j, \\qquad Y_j = C z_j + D u_j,

  with the inputs held over the hyperperiod and ``Y_j`` stacking the exported
  outputs just after each hit (output names ``"y@i"`` for the ``i``-th sample
  instant of the hyperperiod, counted from 0, when there are several rates). For a single rate this is the usual discrete
  ``StateSpace`` with ``dt = period``. States that influence neither the next
  state nor an output (held values that every hit overwrites) are removed.

* **Sampled-data** (continuous states and periodic blocks, delayed reads of
  whole base periods): the exact discrete equivalent at the base period, lifted
  over the hyperperiod like a discrete diagram (:mod:`.sampled_data`).

Not supported (a :class:`~blockrc.errors.DiagramError` says so): continuous
diagrams with delayed inputs (no base period to discretise at), delays that are
not whole base periods or whose history never ends, and non-symbolic blocks.
Inputs of a discrete or sampled-data diagram that change inside a hyperperiod
are not modelled (they are held). The operating-point values of held outputs are
the outputs the periodic blocks compute at ``t0`` from the context's states (they
matter only for blocks that do not hit at ``t0`` and are nonlinear).
"""

from __future__ import annotations

from math import gcd
from typing import Any, Mapping, Optional

import casadi as ca
import control
import numpy as np

from ..errors import DiagramError, ParameterError
from ..framework.context import Context
from ..framework.diagram import Diagram
from ..framework.layout import Layout
from ..framework.sample_time import to_fraction
from ..simulation.evaluation import FusedSystem
from .fused_calls import continuous_part, sample_instant
from .sampled_data import discretize


def _operating_vectors(
    diagram: Diagram, layout: Layout, context: Optional[Context], inputs: Optional[Mapping[str, Any]]
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``xc, xd, p, ext`` of the operating point from a context and input values."""
    flat = diagram.flat
    ctx = context or diagram.create_context()
    xc = np.concatenate([ctx.get_continuous_state(leaf.path).reshape(-1) for leaf in flat.leaves] or [np.zeros(0)])
    xd = np.concatenate([ctx.get_discrete_state(leaf.path).reshape(-1) for leaf in flat.leaves] or [np.zeros(0)])
    p = np.concatenate(
        [
            layout.pack_params(leaf.index, {k: ctx.get_parameter(leaf.path, k) for k in leaf.block.parameters})
            for leaf in flat.leaves
        ]
        or [np.zeros(0)]
    )
    ext = np.zeros(layout.n_external)
    given = dict(inputs or {})
    for name in given:
        if name not in flat.external_inputs:
            raise ParameterError(
                "no such exported input", block=diagram.name, port=name, expected=f"one of {list(flat.external_inputs)}"
            )
    for name, sl in layout.external.items():
        if name in given:
            value = np.asarray(given[name], dtype=float).reshape(-1)
            if value.size not in (1, sl.stop - sl.start):
                raise ParameterError(
                    "operating-point input has the wrong width", block=diagram.name, port=name,
                    expected=f"{sl.stop - sl.start} values", found=f"{value.size} values",
                )
            ext[sl] = value
        else:
            try:
                ext[sl] = ctx.fixed_input(name)
            except DiagramError:
                ext[sl] = 0.0
    return xc, xd, p, ext


def _signal_names(name: str, width: int) -> list[str]:
    return [name] if width == 1 else [f"{name}[{i}]" for i in range(width)]


def _io(diagram: Diagram, layout: Layout) -> tuple[list[str], list[str], list[slice]]:
    flat = diagram.flat
    in_names = [n for name, sl in layout.external.items() for n in _signal_names(name, sl.stop - sl.start)]
    out_slices = [layout.signal[sid] for sid in flat.outputs.values()]
    out_names = [n for name, sl in zip(flat.outputs, out_slices) for n in _signal_names(name, sl.stop - sl.start)]
    return in_names, out_names, out_slices


def _check_supported(diagram: Diagram) -> None:
    flat = diagram.flat
    bad = [leaf.path for leaf in flat.leaves if not leaf.block.symbolic]
    if bad:
        raise DiagramError(
            "linearisation needs symbolic blocks", block=bad[0], found=f"non-symbolic: {bad[:5]}",
            hint="write the block with CasADi operations (symbolic=True)",
        )
    delayed = [leaf.path for leaf in flat.leaves if leaf.block.delayed_inputs]
    if delayed and not flat.rates:
        raise DiagramError(
            "linearisation of a continuous diagram with delayed inputs is not supported", block=delayed[0],
            found=f"delayed inputs in {delayed[:5]}, no periodic block",
            hint="transport delays and moving averages are infinite-dimensional; in a sampled-data diagram whose "
            "delays are whole sample periods they are linearised exactly",
        )


def linearize(
    diagram: Diagram,
    *,
    context: Optional[Context] = None,
    inputs: Optional[Mapping[str, Any]] = None,
    time_s: float = 0.0,
) -> control.StateSpace:
    """Linearise ``diagram`` at an operating point.

    Parameters
    ----------
    diagram : Diagram
        A built diagram, continuous or discrete (see the module docstring).
    context : Context, optional
        States and parameters of the operating point (default: the blocks' defaults).
    inputs : mapping, optional
        Exported input name -> value (default: the context's fixed inputs, else 0).
    time_s : float
        Time of the operating point [s]; for a discrete diagram the hyperperiod
        starts at the first sample instant at or after it.

    Returns
    -------
    control.StateSpace
        Continuous (``dt = 0``) or discrete (``dt`` = the hyperperiod) system with
        the exported inputs and outputs of ``diagram``.

    Raises
    ------
    DiagramError
        For hybrid diagrams, delayed inputs and non-symbolic blocks.
    """
    _check_supported(diagram)
    flat = diagram.flat
    layout = Layout(flat, 2)
    fused = FusedSystem(flat, layout)
    xc, xd, p, ext = _operating_vectors(diagram, layout, context, inputs)
    in_names, out_names, out_slices = _io(diagram, layout)
    if not flat.rates:
        return _continuous(fused, layout, float(time_s), xc, xd, p, ext, in_names, out_names, out_slices, diagram.name)
    if layout.nx or layout.delays:
        start = (context or diagram.create_context()).time
        return _sampled_data(diagram, fused, layout, float(time_s), float(start), xc, xd, p, ext, in_names, out_names,
                             out_slices)
    return _discrete(diagram, fused, layout, float(time_s), xd, p, ext, in_names, out_names, out_slices)


def _continuous(
    fused: FusedSystem, layout: Layout, t0: float, xc: np.ndarray, xd: np.ndarray, p: np.ndarray, ext: np.ndarray,
    in_names: list[str], out_names: list[str], out_slices: list[slice], name: str,
) -> control.StateSpace:
    held = np.zeros(layout.n_held)
    hist = np.zeros(layout.n_history)
    f, sig = continuous_part(fused, fused.t, fused.xc, fused.xd, fused.held, fused.hist, fused.p, fused.ext)
    y = ca.vertcat(*[sig[sl.start : sl.stop] for sl in out_slices]) if out_slices else ca.SX.zeros(0, 1)
    jac = ca.Function(
        "linearize_continuous", [fused.t, fused.xc, fused.xd, fused.held, fused.hist, fused.p, fused.ext],
        [ca.jacobian(f, fused.xc), ca.jacobian(f, fused.ext), ca.jacobian(y, fused.xc), ca.jacobian(y, fused.ext)],
    )
    a, b, c, d = (np.asarray(m, dtype=float) for m in jac(t0, xc, xd, held, hist, p, ext))
    state_names = _continuous_state_names(fused.flat, layout)
    return control.ss(
        a.reshape(layout.nx, layout.nx), b.reshape(layout.nx, len(in_names)), c.reshape(len(out_names), layout.nx),
        d.reshape(len(out_names), len(in_names)), inputs=in_names or None, outputs=out_names or None,
        states=state_names or None, name=f"{name}_linear",
    )


def _discrete(
    diagram: Diagram, fused: FusedSystem, layout: Layout, t0: float, xd0: np.ndarray, p: np.ndarray, ext: np.ndarray,
    in_names: list[str], out_names: list[str], out_slices: list[slice],
) -> control.StateSpace:
    flat = diagram.flat
    clock = flat.clock
    period_ticks = [int(r.period / clock.tick) for r in flat.rates]
    hyper = 1
    for n in period_ticks:
        hyper = hyper // gcd(hyper, n) * n
    k0 = clock.ticks_at_or_after(to_fraction(t0))
    xd = ca.SX.sym("xd", layout.n_xd)
    held = ca.SX.sym("held", layout.n_held)
    u = ca.SX.sym("u", layout.n_external)
    xc = ca.DM.zeros(0, 1)
    hist = ca.DM.zeros(layout.n_history, 1)
    z_xd, z_held = xd, held
    outputs = []
    names: list[str] = []
    for k in range(k0, k0 + hyper):
        hitting = frozenset(r for r in range(len(flat.rates)) if clock.hits(r, k))
        if not hitting:
            continue
        sig, z_xd, z_held = sample_instant(fused, hitting, clock.to_time(k), xc, z_xd, z_held, hist, p, u)
        outputs += [sig[sl.start : sl.stop] for sl in out_slices]
        hit = len(names) // max(len(out_names), 1)
        names += [f"{n}@{hit}" for n in out_names] if len(flat.rates) > 1 else out_names
    z = ca.vertcat(xd, held)
    z_next = ca.vertcat(z_xd, z_held)
    y = ca.vertcat(*outputs) if outputs else ca.SX.zeros(0, 1)
    jac = ca.Function("linearize_discrete", [z, u], [ca.jacobian(z_next, z), ca.jacobian(z_next, u),
                                                     ca.jacobian(y, z), ca.jacobian(y, u)])
    z0 = np.concatenate([xd0, _initial_held(diagram, fused, layout, k0, xd0, p, ext)])
    a, b, c, d = (np.asarray(m, dtype=float) for m in jac(z0, ext))
    nz = z0.size
    a, b = a.reshape(nz, nz), b.reshape(nz, layout.n_external)
    c, d = c.reshape(len(names), nz), d.reshape(len(names), layout.n_external)
    keep = np.any(a != 0, axis=0) | np.any(c != 0, axis=0)
    state_names = _discrete_state_names(flat, layout)
    return control.ss(
        a[np.ix_(keep, keep)], b[keep], c[:, keep], d, clock.to_time(hyper),
        inputs=in_names or None, outputs=names or None,
        states=[s for s, kept in zip(state_names, keep) if kept] or None, name=f"{diagram.name}_linear",
    )


def _initial_held(
    diagram: Diagram, fused: FusedSystem, layout: Layout, k0: int, xd0: np.ndarray, p: np.ndarray, ext: np.ndarray
) -> np.ndarray:
    """Held outputs before tick ``k0``: those of the previous hit of each rate, from the context's states."""
    if layout.n_held == 0:
        return np.zeros(0)
    flat = diagram.flat
    hitting = frozenset(range(len(flat.rates)))
    _, _, held = sample_instant(fused, hitting, flat.clock.to_time(k0), np.zeros(0), xd0, np.zeros(layout.n_held),
                                np.zeros(layout.n_history), p, ext)
    return np.asarray(held, dtype=float).reshape(-1)


def _sampled_data(
    diagram: Diagram, fused: FusedSystem, layout: Layout, t0: float, start_s: float, xc0: np.ndarray, xd0: np.ndarray,
    p: np.ndarray, ext: np.ndarray, in_names: list[str], out_names: list[str], out_slices: list[slice],
) -> control.StateSpace:
    flat = diagram.flat
    eq = discretize(
        fused, layout, t0, xc0, xd0, p, ext, out_slices, out_names, _continuous_state_names(flat, layout),
        _xd_names(flat, layout), _held_names(flat, layout), start_s=start_s,
    )
    nz, nu = eq.a.shape[0], layout.n_external
    return control.ss(
        eq.a, eq.b.reshape(nz, nu), eq.c.reshape(len(eq.output_names), nz), eq.d.reshape(len(eq.output_names), nu),
        eq.dt, inputs=in_names or None, outputs=eq.output_names or None, states=eq.state_names or None,
        name=f"{diagram.name}_linear",
    )


def _continuous_state_names(flat: Any, layout: Layout) -> list[str]:
    names = [f"x{i}" for i in range(layout.nx)]
    for leaf in flat.leaves:
        sl = layout.xc[leaf.index]
        for j, i in enumerate(range(sl.start, sl.stop)):
            names[i] = f"{leaf.path}[{j}]" if sl.stop - sl.start > 1 else leaf.path
    return names


def _xd_names(flat: Any, layout: Layout) -> list[str]:
    names = []
    for leaf in flat.leaves:
        sl = layout.xd[leaf.index]
        names += [f"{leaf.path}:xd[{j}]" for j in range(sl.stop - sl.start)]
    return names


def _held_names(flat: Any, layout: Layout) -> list[str]:
    names = []
    for sid in layout.held_signals:
        sl = layout.held[sid]
        names += [f"{flat.signals[sid].name.replace('.', ':')}:held[{j}]" for j in range(sl.stop - sl.start)]
    return names


def _discrete_state_names(flat: Any, layout: Layout) -> list[str]:
    return _xd_names(flat, layout) + _held_names(flat, layout)
