"""Paper Fig. 3: the equivalent discrete loop used for the analysis of the RC scheme.

With exact feedback linearization, the continuous loop of Fig. 4 seen at the
via-point instants ``t_k = k T`` is the discretised generator

    P(z) = Z{H0(s) M^d(s)} = sum_{j=1..d} B^d(j) z^-j          (eq. 12)

(for d = 3: ``(z^-1 + 4 z^-2 + z^-3) / 6``), so that the whole RC scheme of
Fig. 2 reduces to a loop of discrete blocks, all at the period ``T``:

    e_k = q*_k - y_k                                            (error)
    c   = z^-N / (1 - z^-N) Kp e                                (internal model, eq. 11)
    p   = H(z) z^m (q* + c)                                     (FIR, eq. 3-4, and the sync advance)
    y   = P(z) p

Its loop function (without the internal model) is ``L(z) = H(z) Kp z^m P(z)``
(paper, after eq. 13), ``~ Kp`` because ``z^m P(z)`` is the interpolation
symbol that ``H(z)`` inverts. The advances ``z^m`` (generator lag) and ``z^r``
(the non-causal half of H(z)) cannot be blocks on their own; as in
:func:`blockrc.systems.repetitive_control` they are taken out of the internal
model's delay: ``z^-N z^(m+r) = z^-(N-m-r)`` (``sync_delay``), the via-points
are read ``m + r`` steps ahead (``via_points_ahead``) and the FIR is the causal
``z^-r H(z)``. Causal because ``N >= m + r``.

Run: ``blockrc simulate models/fig3_discrete_loop.py``; its via-point errors
equal those of the continuous RC scheme on the frictionless arm with the exact
model (tests/models/test_models.py checks it).
"""

from __future__ import annotations

import numpy as np

from blockrc import Diagram, DiagramBuilder
from blockrc.blocks import FIR, Delay, DiscreteTransferFunction, Enable, Gain, InternalModel, SequenceSource, Sum
from blockrc.paper.case import load_case
from blockrc.splines import fir_coefficients, knot_values
from blockrc.systems.repetitive_control import rc_timing

#: Ten cycles of tau = 9 T = 4.5 s.
STOP_TIME = 45.0
SIGNALS = ["e", "y", "p"]


def discretised_generator(degree: int, knot_span_s: float, width: int) -> DiscreteTransferFunction:
    """``P(z) = Z{H0 M^d}``: the generator's output at the knots, from its control points."""
    numerator = np.concatenate([[0.0], knot_values(degree)])
    return DiscreteTransferFunction("P_z_H0_Md", numerator, [1.0], period_s=knot_span_s, width=width)


def build(knot_span_s: float = 0.5, kp: float = 1.0, r: int = 4, rc_on_cycle: int = 1, correction_shift: int = 0) -> Diagram:
    """The discrete loop of Fig. 3 on the case file's via-points.

    Parameters
    ----------
    knot_span_s : float
        Sample period ``T`` [s].
    kp : float
        Learning gain ``Kp``.
    r : int
        FIR truncation of H(z).
    rc_on_cycle : int
        First cycle (1-based) whose errors feed the internal model.
    correction_shift : int
        Misalignment of the correction in samples (0: aligned).
    """
    ref = load_case()["reference"]
    via = np.array(ref["via_points"], dtype=float)
    degree, T = int(ref["degree"]), float(knot_span_s)
    width, n_points = via.shape
    timing = rc_timing(n_points, degree, r, correction_shift)
    b = DiagramBuilder("fig3_discrete_loop")
    q_star = b.add(SequenceSource("via_points", via, T, unit="rad"))
    q_ahead = b.add(SequenceSource("via_points_ahead", via, T, shift=timing.advance, unit="rad"))
    error = b.add(Sum("error", "+-", width=width))
    gate = b.add(Enable("rc_on", T, (rc_on_cycle - 1) * n_points * T, width=width))
    gain = b.add(Gain("Kp", kp, width=width))
    sync = b.add(Delay("sync_delay", timing.correction_delay, T, width=width) if timing.correction_delay
                 else Gain("sync_delay", 1.0, width=width))
    memory = b.add(InternalModel("internal_model", n_points, T, width=width))
    corrected = b.add(Sum("corrected", "++", width=width))
    h_fir = b.add(FIR("H_z", fir_coefficients(degree, r), T, width=width))
    plant = b.add(discretised_generator(degree, T, width))
    b.connect(q_star.output("y"), error.input("u0"))
    b.connect(plant.output("y"), error.input("u1"))
    b.connect(error.output("y"), gate.input("u"))
    b.connect(gate.output("y"), gain.input("u"))
    b.connect(gain.output("y"), sync.input("u"))
    b.connect(sync.output("y"), memory.input("u"))
    b.connect(q_ahead.output("y"), corrected.input("u0"))
    b.connect(memory.output("y"), corrected.input("u1"))
    b.connect(corrected.output("y"), h_fir.input("u"))
    b.connect(h_fir.output("y"), plant.input("u"))
    b.export_output(error.output("y"), "e")
    b.export_output(plant.output("y"), "y")
    b.export_output(h_fir.output("y"), "p")
    return b.build()
