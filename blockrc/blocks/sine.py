"""Sine-wave source."""

from __future__ import annotations

import math
from typing import Any, Optional

import casadi as ca
import numpy as np

from ..errors import ParameterError
from ..framework.block import LeafBlock
from ..framework.sample_time import Continuous
from ..framework.checks import broadcast_vectors, real_vector


class Sine(LeafBlock):
    """Sine-wave source, scalar or vector.

    Ports
    -----
    y : output, width: the common length of the vector parameters (scalars
        broadcast)

    Equations
    ---------
    y(t) = bias + amplitude * sin(omega * t + phase),  omega = 2 pi frequency_hz

    Timing: continuous.

    Parameters
    ----------
    name : str
        Block name.
    amplitude : float or array_like
        Amplitude. Default 1.
    frequency_hz : float or array_like, optional
        Frequency [Hz]; give it or ``omega``, not both.
    omega : float or array_like, optional
        Angular frequency [rad/s].
    phase : float or array_like
        Phase [rad] at t = 0. Default 0.
    bias : float or array_like
        Offset added to the wave. Default 0.

    Notes
    -----
    The tunable parameters are ``amplitude``, ``omega``, ``phase`` and ``bias``
    (vectors of the output width).

    Examples
    --------
    >>> s = Sine("s", amplitude=[1.0, 2.0], frequency_hz=0.5)
    >>> s.outputs[0].width, s.parameters["omega"]
    (2, array([3.14159265, 3.14159265]))
    """

    def __init__(
        self,
        name: str,
        amplitude: Any = 1.0,
        frequency_hz: Optional[Any] = None,
        *,
        omega: Optional[Any] = None,
        phase: Any = 0.0,
        bias: Any = 0.0,
    ) -> None:
        super().__init__(name)
        if (frequency_hz is None) == (omega is None):
            raise ParameterError(
                "give exactly one of frequency_hz and omega", block=name, parameter="frequency_hz, omega",
                expected="one of them", found=f"frequency_hz={frequency_hz!r}, omega={omega!r}",
            )
        if omega is None:
            with np.errstate(over="ignore"):  # a frequency so high that omega overflows is refused below
                w = 2.0 * math.pi * real_vector(frequency_hz, name, "frequency_hz")
            w = real_vector(w, name, "frequency_hz")
        else:
            w = real_vector(omega, name, "omega")
        values = {
            "amplitude": real_vector(amplitude, name, "amplitude"),
            "omega": w,
            "phase": real_vector(phase, name, "phase"),
            "bias": real_vector(bias, name, "bias"),
        }
        width = broadcast_vectors(values, name)
        for key, value in values.items():
            self.declare_parameter(key, value if value.size == width else value.repeat(width))
        self.declare_output(
            "y",
            lambda t, x, u, p: p["bias"] + p["amplitude"] * ca.sin(p["omega"] * t + p["phase"]),
            width=width,
            depends_on=(),
        )
        self.declare_sample_time(Continuous())
