"""The nominal repetitive loop of Fig. 3, built from the library's blocks.

In nominal conditions the feedback-linearised arm tracks its reference
exactly, so the plant seen by the repetitive loop is the B-spline generator
itself: ``q(t) = q*(t)``, ``P(z) = Z{H0 M^d}`` (paper eq. 12). This module
wraps the generator (:func:`blockrc.systems.bspline_generator`, a zero-order
hold and ``d`` moving averages) with the repetitive controller of Fig. 2
(:func:`blockrc.systems.repetitive_control.repetitive_control`) and simulates
it, to confirm what condition (13) says about a gain ``K_p``.
"""

from __future__ import annotations

from typing import Optional

import numpy as np

from ...framework.diagram import Diagram
from ..case import PaperCase
from ...simulation import SimulationOptions, simulate
from ...splines import fir_control_points
from ...systems import bspline_generator
from ...systems.repetitive_control import repetitive_control


def nominal_loop(case: PaperCase, kp: float, r: Optional[int] = None, name: str = "nominal_rc") -> Diagram:
    """Fig. 3: the generator as the plant, learning from ``t = 0`` with gain ``kp``.

    Ports
    -----
    q : output, width 2 -- the generator's (= the nominal arm's) trajectory [rad]
    e : output, width 2 -- the via-point error sequence
    p : output, width 2 -- the control points applied
    """
    r = case.fir_r if r is None else r
    hold = case.hold_sequence(fir_control_points(case.via_points, case.degree, r))
    generator = bspline_generator("generator", case.degree, case.knot_span_s, 2, hold, max_derivative=0)
    return repetitive_control(name, generator, case.via_points, case.knot_span_s, case.degree, r, kp=kp)


def nominal_via_errors(
    case: PaperCase, kp: float, cycles: int, r: Optional[int] = None, options: Optional[SimulationOptions] = None
) -> np.ndarray:
    """Per-cycle via-point error ``max_k |q*_k - q(k T)|`` of the nominal loop.

    Returns
    -------
    numpy.ndarray
        Shape ``(cycles,)`` [rad].
    """
    diagram = nominal_loop(case, kp, r)
    n, T = case.n_points, case.knot_span_s
    result = simulate(diagram, cycles * case.period_s, options=options or SimulationOptions(rtol=1e-10, atol=1e-12))
    t_k = np.arange(cycles * n) * T
    q = np.asarray(result.sample("q", t_k), dtype=float)
    errors = case.via_points[:, np.arange(cycles * n) % n].T - q
    return np.abs(errors).reshape(cycles, 2 * n).max(axis=1)


def discrete_nominal_loop(case: PaperCase, kp: float, r: Optional[int] = None, name: str = "nominal_rc_discrete") -> Diagram:
    """Fig. 3 with the exact discretisation ``P(z)`` as the plant (discrete blocks only).

    The plant is a :class:`~blockrc.blocks.DiscreteTransferFunction` of
    :func:`.spline_plant.transfer_function`, sampled by the loop's hold at the
    same instants, so the whole loop is discrete and
    :func:`~blockrc.analysis.linearize.linearize` applies to it.
    """
    from ...blocks import DiscreteTransferFunction
    from ...framework.diagram import DiagramBuilder
    from ...analysis import spline_plant

    r = case.fir_r if r is None else r
    b = DiagramBuilder("plant")
    plant = b.add(DiscreteTransferFunction("P", spline_plant.transfer_function(case.degree, case.knot_span_s), width=2))
    b.export_input(plant.input("u"), "p")
    b.export_output(plant.output("y"), "q")
    return repetitive_control(name, b.build(), case.via_points, case.knot_span_s, case.degree, r, kp=kp)


def discrete_nominal_cycle_rate(case: PaperCase, kp: float, r: Optional[int] = None) -> float:
    """Spectral radius per cycle of the discrete Fig. 3 loop, by :func:`~blockrc.analysis.linearize.linearize`.

    The one-tick map ``A`` of the linearised loop is raised to the ``N``-th power;
    the counters of the via-point sources (whose outputs do not depend smoothly
    on them) are left out -- they form a separate block of ``A``.
    """
    from ...analysis.linearize import linearize

    sys = linearize(discrete_nominal_loop(case, kp, r))
    keep = [i for i, label in enumerate(sys.state_labels) if "/via_points" not in label]
    a = np.asarray(sys.A)[np.ix_(keep, keep)]
    return float(np.max(np.abs(np.linalg.eigvals(np.linalg.matrix_power(a, case.n_points)))))
