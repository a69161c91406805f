"""Paper Fig. 2: the discrete repetitive controller around the arm loop of Fig. 4.

The continuous subsystem P(s) (``arm_loop``: generator, inverse-dynamics PD law
(16) and the arm) is wrapped by :func:`blockrc.systems.repetitive_control`,
which runs at the knot span ``T``:

    e_k     = q*_k - q(k T)                          (sampler, error)
    c_{k+N} = c_k + Kp e_k                            (eq. 11, from cycle 5 on)
    p_k     = sum_{|i| <= r} h(i) (q* + c)_{k+m-i}    (H(z), eq. 3-4, r = 4)

with the synchronising delays (``r`` for the FIR, ``m = (d + 1) / 2`` for the
generator) taken out of the internal model's ``N`` steps, so the loop is causal
because ``N = 9 >= m + r = 6``. The via-point error vanishes cycle after cycle
despite the model error and the plant's friction.

Options: ``--gamma G --seed S`` (the controller's model), ``--knot-span-s T``,
``--kp K``, ``--correction-shift 1`` (misaligned by one via-point: diverges).
``--plant FILE.fmu`` replaces the arm by an arm FMU (e.g. ``fmus/arm_me_fmi2.fmu``,
through :func:`blockrc.fmi.importing.arm_plant_from_fmu`, started on the
reference like the native arm, with the FMU's own parameter values);
``--communication-period-s H`` sets a Co-Simulation FMU's step.

Run: ``blockrc simulate models/fig2_rc.py --gamma 0.1``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Optional

from blockrc import Diagram
from blockrc.paper import PaperCase, initial_arm_state, rc_scheme

#: Ten cycles of tau = 9 T = 4.5 s.
STOP_TIME = 45.0
SIGNALS = ["q", "e", "p"]
#: How ``blockrc report`` linearises it: the loop opened where the repetitive
#: controller's control points enter the arm loop, after the learning starts (4 tau).
LINEARIZATION = {"open_at": "arm_loop.p", "time_s": 18.0}


def plant_block(plant: Optional[Path], case: PaperCase, communication_period_s: Optional[float] = None) -> Any:
    """The true arm: the case file's arm (``plant=None``), or the arm FMU at ``plant``."""
    if plant is None:
        return case.plant
    from blockrc.paper.arm_fmu import arm_plant_from_fmu

    q0, qd0 = initial_arm_state(case, case.hold_sequence(case.fir_control_points))
    return arm_plant_from_fmu(Path(plant), "arm", q0, qd0, communication_period_s=communication_period_s)


def build(
    plant: Optional[Path] = None, gamma: float = 0.0, seed: int = 0, knot_span_s: float = 0.5, kp: float = 1.0,
    correction_shift: int = 0, communication_period_s: Optional[float] = None,
) -> Diagram:
    """The RC scheme of Fig. 2 on the arm (PD law, learning from cycle 5).

    Parameters
    ----------
    plant : Path, optional
        An arm FMU that replaces the arm; default the case file's arm.
    gamma, seed : float, int
        Uncertainty level of the controller's model and the seed of its draw.
    knot_span_s : float
        Knot span ``T`` [s].
    kp : float
        Learning gain ``Kp``.
    correction_shift : int
        Misalignment of the correction in via-points (0: the paper's scheme).
    communication_period_s : float, optional
        Step of a Co-Simulation FMU plant [s] (default 1 ms).
    """
    case = PaperCase.from_file().with_knot_span(knot_span_s)
    model = case.plant.with_uncertainty(gamma, seed)
    return rc_scheme(
        case, model, name="fig2_rc", correction_shift=correction_shift,
        plant=plant_block(plant, case, communication_period_s), kp=kp,
    )
