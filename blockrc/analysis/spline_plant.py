"""The discretised B-spline generator ``P(z) = Z{H0(s) M^d(s)}`` (paper eq. 12).

The generator of Sec. 2.1 is a zero-order hold ``H0`` of one knot span ``T``
followed by ``d`` moving averages ``M(s) = (1 - e^{-sT}) / (T s)``. Its response
to one unit control point (a Kronecker pulse at ``k = 0``, held on ``[0, T)``) is
the box of width ``T`` convolved ``d`` times with the normalised box ``1/T`` on
``[0, T]``, i.e. the cardinal B-spline of degree ``d`` in spans:

.. math::

    g(t) = B^d(t / T), \\qquad \\operatorname{supp} B^d = [0, d + 1].

The pulse transfer function is the z-transform of the samples of that response
at the sample instants ``t = k T``:

.. math::

    P(z) = \\sum_{k \\ge 0} B^d(k) z^{-k} = \\sum_{j=1}^{d} B^d(j) z^{-j},

because ``B^d(0) = B^d(d + 1) = 0``. The coefficients are the knot values of
:func:`blockrc.splines.knot_values` (exact rationals, e.g. ``1/6, 2/3, 1/6``
for ``d = 3``). This is exact: no Pade approximation of the delays
``e^{-sT}`` is involved (a Pade shortcut would give a rational ``P(z)`` of the
wrong order, because ``M`` is not rational). Equivalently, the impulse-invariant
transform of ``H0 M^d`` is the sampled pulse response, and the pulse response of
a hold followed by any LTI filter is exactly that filter's step response minus
its one-span delayed copy, here ``B^d``.

:func:`sampled_pulse_response` recomputes the same numbers independently, by
simulating the library's own blocks (a pulse source, :class:`ZeroOrderHold`
and ``d`` :class:`MovingAverage` blocks) and reading the output at ``t = k T``.
"""

from __future__ import annotations

from typing import Optional

import control
import numpy as np

from ..blocks import MovingAverage, SequenceSource, ZeroOrderHold
from ..framework.checks import check_int, check_real
from ..framework.diagram import Diagram, DiagramBuilder
from ..simulation import SimulationOptions, simulate
from ..splines import knot_values


def pulse_response(degree: int) -> np.ndarray:
    """Pulse response of ``Z{H0 M^d}`` at ``k = 0, ..., d + 1``.

    Parameters
    ----------
    degree : int
        Spline degree ``d >= 1`` (number of moving averages).

    Returns
    -------
    numpy.ndarray
        Shape ``(d + 2,)``: ``[0, B^d(1), ..., B^d(d), 0]`` (dimensionless; the
        response to a unit control point). Independent of ``T``.

    Examples
    --------
    >>> pulse_response(3) * 6
    array([0., 1., 4., 1., 0.])
    """
    degree = check_int(degree, "spline_plant", "degree", 1)
    return np.concatenate([[0.0], knot_values(degree), [0.0]])


def transfer_function(degree: int, knot_span_s: float) -> control.TransferFunction:
    """``P(z) = sum_j B^d(j) z^-j`` as a discrete python-control system.

    Parameters
    ----------
    degree : int
        Spline degree ``d >= 1``.
    knot_span_s : float
        Sample period ``T`` [s].

    Returns
    -------
    control.TransferFunction
        SISO, ``dt = T``, numerator ``[B(1), ..., B(d)]`` over ``z^d``.
    """
    T = check_real(knot_span_s, "spline_plant", "knot_span_s", positive=True)
    coefficients = pulse_response(degree)[1:-1]
    den = np.zeros(degree + 1)
    den[0] = 1.0
    return control.tf(np.concatenate([[0.0], coefficients]), den, T)


def generator_pulse_diagram(degree: int, knot_span_s: float, name: str = "spline_plant_pulse") -> Diagram:
    """ZOH + ``d`` moving averages driven by one unit pulse at ``t = 0``.

    Ports
    -----
    y : output -- ``M^d H0 u`` with ``u_0 = 1``, ``u_k = 0`` for ``k >= 1``.
    """
    degree = check_int(degree, name, "degree", 1)
    T = check_real(knot_span_s, name, "knot_span_s", positive=True)
    pulse = np.zeros(degree + 3)
    pulse[0] = 1.0
    b = DiagramBuilder(name)
    src = b.add(SequenceSource("pulse", pulse, T, cyclic=False))
    zoh = b.add(ZeroOrderHold("zoh", T, width=1))
    b.connect(src.output("y"), zoh.input("u"))
    stage = zoh.output("y")
    for j in range(1, degree + 1):
        ma = b.add(MovingAverage(f"ma{j}", T))
        b.connect(stage, ma.input("u"))
        stage = ma.output("y")
    b.export_output(stage, "y")
    return b.build()


def sampled_pulse_response(
    degree: int, knot_span_s: float, options: Optional[SimulationOptions] = None
) -> np.ndarray:
    """Pulse response of ZOH + ``M^d`` by simulating the library's blocks.

    Parameters
    ----------
    degree : int
        Spline degree ``d >= 1``.
    knot_span_s : float
        ``T`` [s].
    options : SimulationOptions, optional
        Default: ``rtol=1e-11, atol=1e-13``.

    Returns
    -------
    numpy.ndarray
        Shape ``(d + 2,)``: the output sampled at ``t = k T``, ``k = 0..d+1``;
        equal to :func:`pulse_response` up to the integration tolerance.
    """
    diagram = generator_pulse_diagram(degree, knot_span_s)
    T = float(knot_span_s)
    result = simulate(diagram, (degree + 1) * T, options=options or SimulationOptions(rtol=1e-11, atol=1e-13))
    t_k = np.arange(degree + 2) * T
    return np.asarray(result.sample("y", t_k), dtype=float).reshape(-1)
