"""The repetitive controller of paper §3 (Fig. 2) as a reusable builder."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from ..blocks import FIR, Delay, Enable, Gain, InternalModel, SequenceSource, Sum, ZeroOrderHold
from ..framework.checks import check_int, check_real
from ..errors import DiagramError, ParameterError
from ..framework.diagram import Diagram, DiagramBuilder
from ..framework.ports import PortRef
from ..splines import cyclic_control_points, fir_coefficients, via_point_lag


@dataclass(frozen=True)
class RcTiming:
    """The delays that make the loop of Fig. 2 causal and synchronous.

    Attributes
    ----------
    n_points : int
        ``N``, via-points per cycle (the internal model's period).
    lag : int
        ``m = (d + 1) / 2``: spans from a control point's application to its via-point.
    r : int
        Half-length of the FIR H(z) (its non-causal part, made causal by ``r`` delays).
    advance : int
        ``L = m + r``: the FIR is fed the corrected via-points ``L`` steps ahead.
    correction_delay : int
        ``N - L (+ shift)``: steps between measuring an error and using it in the
        internal model, so that ``c_{k+N} = c_k + Kp e_k`` acts on the same via-point.
    """

    n_points: int
    lag: int
    r: int
    advance: int
    correction_delay: int


def rc_timing(n_points: int, degree: int, r: int, correction_shift: int = 0) -> RcTiming:
    """The loop's synchronising delays; raises if ``N < m + r`` (not causal)."""
    m = via_point_lag(degree)
    if m.denominator != 1:
        raise ParameterError(
            "the repetitive loop needs an odd spline degree (via-points on knots)",
            parameter="degree", expected="odd degree", found=degree,
        )
    lag = int(m)
    advance = lag + r
    delay = n_points - advance + correction_shift
    if n_points < advance or delay < 0:
        raise DiagramError(
            "the repetitive loop is not causal: it needs N >= m + r",
            expected=f"N >= {advance} (m = {lag}, r = {r})", found=f"N = {n_points}",
            hint="use a shorter FIR (smaller r) or more via-points per cycle",
        )
    return RcTiming(n_points, lag, r, advance, delay)


def repetitive_control(
    name: str,
    plant_loop: Diagram,
    via_points: np.ndarray,
    knot_span_s: float,
    degree: int = 3,
    r: Optional[int] = 4,
    kp: float = 1.0,
    enable_at_s: float = 0.0,
    control_input: str = "p",
    measured_output: str = "q",
    correction_shift: int = 0,
) -> Diagram:
    """Wrap a plant loop with the discrete repetitive controller of Fig. 2.

    The loop runs at the knot span ``T``. At ``t_k = k T`` the measured output is
    sampled and compared with the via-point, ``e_k = q*_k - y(t_k)``; the internal
    model ``1 / (1 - z^{-N})`` accumulates the corrections,
    ``c_{k+N} = c_k + Kp e_k`` (eq. 11), from ``enable_at_s`` on; the FIR ``H(z)``
    (eq. 3) turns the corrected via-points ``q*_k + c_k`` into control points. The
    library inserts the synchronising delays (:func:`rc_timing`): the FIR is fed
    ``L = m + r`` steps ahead, so control point ``p_j`` (applied at ``j T``) is
    ``sum_i h(i) (q* + c)_{j + m - i}``, which the generator reaches at ``(j + m) T``.

    Ports
    -----
    plant loop outputs : every exported output of ``plant_loop`` is exported
    e : output, width m -- the via-point error sequence, held
    p : output, width m -- the control points applied

    Parameters
    ----------
    name : str
        Name of the new diagram.
    plant_loop : Diagram
        The continuous subsystem P(s) of Fig. 2 (e.g. generator + controller +
        plant, Fig. 4) with input ``control_input`` (control points, width m) and
        output ``measured_output`` (width m).
    via_points : ndarray, shape (m, N)
        The cyclic via-points ``q*_k``.
    knot_span_s : float
        ``T`` [s].
    degree : int
        Spline degree of the generator inside ``plant_loop`` (odd).
    r : int or None
        FIR truncation; ``None`` uses the exact cyclic inverse as a length-N FIR.
    kp : float
        The learning gain ``Kp``.
    enable_at_s : float
        The internal model is fed errors from this instant on (the paper: 4 cycles).
    correction_shift : int
        Extra delay (+) or advance (-) of the correction, in via-points; 0 is the
        paper's scheme. Non-zero values exist to study misalignment (they diverge).

    Returns
    -------
    Diagram
    """
    T = check_real(knot_span_s, name, "knot_span_s", positive=True)
    b = DiagramBuilder(name)
    loop = b.add(plant_loop)
    ports = add_learning_loop(b, via_points, T, degree, r, check_real(kp, name, "kp"), enable_at_s, correction_shift)
    b.connect(loop.output(measured_output), ports.measured)
    b.connect(ports.control_points, loop.input(control_input))
    for out in plant_loop.output_names:
        b.export_output(loop.output(out), out)
    b.export_output(ports.error, "e")
    b.export_output(ports.control_points, "p")
    return b.build()


@dataclass(frozen=True)
class LearningLoopPorts:
    """Where :func:`add_learning_loop` connects to the plant loop.

    Attributes
    ----------
    measured : PortRef
        Input: the measured output ``y``, sampled at ``k T``.
    control_points : PortRef
        Output: the control points for the generator (held).
    error : PortRef
        Output: the via-point error ``e_k`` (held).
    """

    measured: PortRef
    control_points: PortRef
    error: PortRef


def add_learning_loop(
    b: DiagramBuilder,
    via_points: np.ndarray,
    knot_span_s: float,
    degree: int,
    r: Optional[int],
    kp: float,
    enable_at_s: float,
    correction_shift: int = 0,
    unit: Optional[str] = None,
) -> LearningLoopPorts:
    """Add the discrete part of Fig. 2 to ``b`` (see :func:`repetitive_control`).

    Adds the blocks ``via_points``, ``via_points_ahead``, ``sampler``, ``error``,
    ``enable``, ``kp``, ``sync_delay`` (when needed), ``internal_model``,
    ``corrected`` and ``fir``, wired with the synchronising delays of
    :func:`rc_timing`, and returns the ports that meet the plant loop: a diagram
    that keeps the plant outside (an exported controller) uses it as well as
    :func:`repetitive_control`. ``unit`` is the via-points' unit (plots, exports).
    """
    via = np.atleast_2d(np.asarray(via_points, dtype=float))
    width, n_points = via.shape
    T = knot_span_s
    h, r_eff = _fir(via, degree, r)
    timing = rc_timing(n_points, degree, r_eff, correction_shift)
    past = np.stack([via[:, (timing.advance - l) % n_points] for l in range(2 * r_eff, 0, -1)])  # oldest first
    ref_now = b.add(SequenceSource("via_points", via, T, unit=unit))
    ref_ahead = b.add(SequenceSource("via_points_ahead", via, T, shift=timing.advance, unit=unit))
    sampler = b.add(ZeroOrderHold("sampler", T, width=width))
    err = b.add(Sum("error", "+-", width=width))
    gate = b.add(Enable("enable", T, enable_at_s, width=width))
    gain = b.add(Gain("kp", kp, width=width))
    im = b.add(InternalModel("internal_model", n_points, T, width=width))
    corrected = b.add(Sum("corrected", "++", width=width))
    fir = b.add(FIR("fir", h, T, width=width, initial_inputs=past.reshape(-1)))
    b.connect(ref_now.output("y"), err.input("u0"))
    b.connect(sampler.output("y"), err.input("u1"))
    b.connect(err.output("y"), gate.input("u"))
    b.connect(gate.output("y"), gain.input("u"))
    if timing.correction_delay:
        delay = b.add(Delay("sync_delay", timing.correction_delay, T, width=width))
        b.connect(gain.output("y"), delay.input("u"))
        b.connect(delay.output("y"), im.input("u"))
    else:
        b.connect(gain.output("y"), im.input("u"))
    b.connect(ref_ahead.output("y"), corrected.input("u0"))
    b.connect(im.output("y"), corrected.input("u1"))
    b.connect(corrected.output("y"), fir.input("u"))
    return LearningLoopPorts(sampler.input("u"), fir.output("y"), err.output("y"))


def _fir(via: np.ndarray, degree: int, r: Optional[int]) -> tuple[np.ndarray, int]:
    """FIR taps h(-r..r) (causal order) and r; the exact inverse as an N-periodic FIR."""
    if r is not None:
        r = check_int(r, "repetitive_control", "r", 0)
        return fir_coefficients(degree, r), r
    n = via.shape[1]
    impulse = np.zeros(n)
    impulse[0] = 1.0
    g = cyclic_control_points(impulse[None, :], degree)[0]  # periodic inverse kernel, g[k] = h(k mod N)
    r_exact = (n - 1) // 2
    taps = np.array([g[i % n] for i in range(-r_exact, r_exact + 1)])
    if n % 2 == 0:
        raise ParameterError("the exact inverse as an FIR needs an odd number of via-points", found=n)
    return taps, r_exact
