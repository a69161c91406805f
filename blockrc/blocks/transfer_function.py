"""Continuous-time SISO transfer function."""

from __future__ import annotations

from typing import Any, Optional

from ..errors import ParameterError
from ._lti import controllable_canonical, is_control_system, require_continuous, siso_coefficients
from .state_space import StateSpace


class TransferFunction(StateSpace):
    """Continuous-time SISO transfer function ``Y(s) / U(s) = num(s) / den(s)``.

    Ports
    -----
    u : input, width 1
    y : output, width 1; direct feedthrough only if the function is biproper

    Equations
    ---------
    H(s) = (b_0 s^n + ... + b_n) / (a_0 s^n + ... + a_n), realised in
    controllable canonical form (as ``scipy.signal.tf2ss``) with zero initial
    state: ``x' = A x + B u``, ``y = C x + D u``, ``x(0) = 0``.

    Timing: continuous (inherited for a constant gain ``num / den``).

    Parameters
    ----------
    name : str
        Block name.
    num : array_like or control.TransferFunction
        Numerator coefficients, highest power of s first; or a continuous SISO
        python-control transfer function (``dt == 0``; then ``den`` must be
        left out).
    den : array_like, optional
        Denominator coefficients, highest power first. The function must be
        proper: ``deg num <= deg den``.

    Notes
    -----
    The tunable parameters are those of the realisation (A, B, C, D), see
    :class:`~blockrc.blocks.state_space.StateSpace`.

    Examples
    --------
    >>> lag = TransferFunction("lag", [1.0], [0.5, 1.0])
    >>> lag.parameters["A"], lag.parameters["C"]
    (array([[-2.]]), array([[2.]]))
    """

    def __init__(self, name: str, num: Any, den: Optional[Any] = None) -> None:
        if is_control_system(num, "TransferFunction"):
            if den is not None:
                raise ParameterError(
                    "give either a control.TransferFunction or num and den", block=name, parameter="den",
                    expected="None with a control.TransferFunction", found=repr(den),
                )
            require_continuous(num.dt, name, "use DiscreteTransferFunction for a discrete-time system")
            num, den = siso_coefficients(num, name)
        elif den is None:
            raise ParameterError("den is required", block=name, parameter="den", expected="coefficients", found=None)
        A, B, C, D = controllable_canonical(num, den, name)
        super().__init__(name, A, B, C, D)
