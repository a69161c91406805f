"""Step source."""

from __future__ import annotations

from typing import Any

import casadi as ca

from ..errors import ParameterError, SampleTimeError
from ..framework.block import LeafBlock
from ..framework.sample_time import ConstantSampleTime, TimeLike, to_fraction
from ..framework.checks import broadcast_vectors, real_vector

class Step(LeafBlock):
    """Step source: ``initial`` before ``step_time_s``, ``final`` from it on.

    Ports
    -----
    y : output, width ``len(initial)`` or ``len(final)`` (scalars broadcast)

    Equations
    ---------
    y(t) = initial for t < step_time,  y(t) = final for t >= step_time

    Timing: one time event at ``step_time`` (the discrete state records that the
    step happened): the scheduler ends an integration interval exactly there, so
    no solver step contains the jump, and a periodic block hitting at the same
    instant sees ``final`` (rule E2). ``step_time`` is read exactly like a sample
    time (``0.1`` is one tenth), so it coincides with the ticks of periodic
    blocks. For ``step_time_s == 0`` the block is constant (``final``).

    Parameters
    ----------
    name : str
        Block name.
    step_time_s : float, str or Fraction
        Switching instant [s], >= 0.
    initial, final : float or array_like
        Output before and after the step (tunable). Defaults 0 and 1.

    Examples
    --------
    >>> step = Step("r", 0.5, initial=0.0, final=[1.0, 2.0])
    >>> step.outputs[0].width, [e.name for e in step.time_events]
    (2, ['step'])
    """

    def __init__(self, name: str, step_time_s: TimeLike = 0, initial: Any = 0.0, final: Any = 1.0) -> None:
        super().__init__(name)
        try:
            step_time = to_fraction(step_time_s, "step_time_s")
        except SampleTimeError as exc:
            raise ParameterError(
                "step_time_s must be a finite number", block=name, parameter="step_time_s", found=repr(step_time_s)
            ) from exc
        if step_time < 0:
            raise ParameterError(
                "step_time_s must not be negative", block=name, parameter="step_time_s",
                expected=">= 0", found=float(step_time),
            )
        values = {"initial": real_vector(initial, name, "initial"), "final": real_vector(final, name, "final")}
        width = broadcast_vectors(values, name)
        for key, value in values.items():
            self.declare_parameter(key, value if value.size == width else value.repeat(width))
        if step_time == 0:
            self.declare_output("y", lambda t, x, u, p: p["final"], width=width, depends_on=())
            self.declare_sample_time(ConstantSampleTime())
            return
        switch = float(step_time)
        self.declare_discrete_state([0.0])
        self.declare_output(
            "y", lambda t, x, u, p: ca.if_else(x.discrete[0] > 0.5, p["final"], p["initial"]), width=width, depends_on=()
        )
        self.declare_time_event(
            "step", lambda t, x, p: ca.if_else(x.discrete[0] > 0.5, ca.inf, switch),
            update=lambda t, x, u, p: ca.DM([1.0]),
        )
