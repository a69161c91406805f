"""Discrete-time transfer function in powers of z^-1."""

from __future__ import annotations

from typing import Any, Optional

import numpy as np

from ..errors import ParameterError
from ..framework.block import LeafBlock
from ..framework.sample_time import TimeLike
from ..framework.checks import check_int, check_state_size, real_vector
from ._lti import discrete_period, divide_by_leading, is_control_system, polynomial, siso_coefficients


class DiscreteTransferFunction(LeafBlock):
    """Discrete transfer function ``H(z) = B(z^-1) / A(z^-1)``, elementwise on vectors.

    Ports
    -----
    u : input, width w
    y : output, width w; direct feedthrough only if b_0 != 0

    Equations
    ---------
    H(z) = (b_0 + b_1 z^-1 + ... + b_N z^-N) / (a_0 + a_1 z^-1 + ... + a_N z^-N),
    i.e. ``a_0 y_k = sum_i b_i u_{k-i} - sum_{i>=1} a_i y_{k-i}``, zero initial
    conditions. Realised in transposed direct form II with the operations of
    ``scipy.signal.lfilter(b, a, u)`` (coefficients divided by a_0):
    ``y_k = z_0 + b_0 u_k``, ``z_i <- z_{i+1} + b_{i+1} u_k - a_{i+1} y_k``.

    Timing: periodic(period, offset); the output is held between hits.

    Parameters
    ----------
    name : str
        Block name.
    num : array_like or control.TransferFunction
        ``b_0, b_1, ...`` in powers of z^-1 (the ``b`` of ``lfilter``); or a
        discrete SISO python-control transfer function (``dt > 0`` or ``True``;
        its coefficients are in powers of z, numerator degree <= denominator
        degree), then ``den`` must be left out.
    den : array_like, optional
        ``a_0, a_1, ...`` in powers of z^-1, ``a_0 != 0``.
    period_s : float, optional
        Sample period [s]; default the system's ``dt`` (must agree if both are
        given). Required with coefficient lists.
    offset_s : float
        First hit [s]. Default 0.
    width : int
        Signal width; each element is filtered independently. Default 1.

    Notes
    -----
    The normalised coefficients are the tunable parameters ``num`` and ``den``
    (``den[0]`` is 1 and is not used). ``b_0 == 0`` at construction means no
    feedthrough, and it must then stay zero.

    Examples
    --------
    >>> lp = DiscreteTransferFunction("lp", [0.5], [1.0, -0.5], period_s=0.01)
    >>> lp.initial_discrete_state
    array([0.])
    """

    def __init__(
        self,
        name: str,
        num: Any,
        den: Optional[Any] = None,
        *,
        period_s: Optional[TimeLike] = None,
        offset_s: TimeLike = 0,
        width: int = 1,
    ) -> None:
        super().__init__(name)
        hint = "use TransferFunction for a continuous system, or discretise it with control.c2d"
        if is_control_system(num, "TransferFunction"):
            if den is not None:
                raise ParameterError(
                    "give either a control.TransferFunction or num and den", block=name, parameter="den",
                    expected="None with a control.TransferFunction", found=repr(den),
                )
            period = discrete_period(num.dt, period_s, name, hint)
            b, a = self._from_powers_of_z(*siso_coefficients(num, name), name)
        else:
            if den is None:
                raise ParameterError("den is required", block=name, parameter="den", expected="coefficients", found=None)
            period = discrete_period(None, period_s, name, hint)
            b = real_vector(num, name, "num")
            a = real_vector(den, name, "den")
        if a[0] == 0:
            raise ParameterError(
                "the leading denominator coefficient a_0 must not be zero", block=name, parameter="den",
                expected="den[0] != 0", found=a.tolist(),
            )
        w = check_int(width, name, "width", 1)
        size = max(a.size, b.size)
        b, a = divide_by_leading(np.concatenate((b, np.zeros(size - b.size))),
                                 np.concatenate((a, np.zeros(size - a.size))), name)
        order = size - 1
        check_state_size(order * w, name, "den, width")
        feedthrough = bool(b[0] != 0)
        self.declare_input("u", w)
        self.declare_parameter("num", b)
        self.declare_parameter("den", a)
        self.declare_discrete_state(np.zeros(order * w))

        def slot(z: Any, i: int) -> Any:
            return z[i * w : (i + 1) * w]

        def output(t: Any, x: Any, u: Any, p: Any) -> Any:
            if order == 0:
                return p["num"][0] * u[0] if feedthrough else np.zeros(w)
            z0 = slot(x.discrete, 0)
            return z0 + p["num"][0] * u[0] if feedthrough else z0

        def update(t: Any, x: Any, u: Any, p: Any) -> Any:
            y = output(t, x, u, p)
            z, b_, a_ = x.discrete, p["num"], p["den"]
            new = [slot(z, i + 1) + u[0] * b_[i + 1] - y * a_[i + 1] for i in range(order - 1)]
            new.append(u[0] * b_[order] - y * a_[order])
            return new

        self.declare_periodic_update(period, offset_s, update if order else None)
        self.declare_output("y", output, width=w, depends_on="all" if feedthrough else ())

    @staticmethod
    def _from_powers_of_z(num: np.ndarray, den: np.ndarray, block: str) -> tuple[np.ndarray, np.ndarray]:
        """``b, a`` in powers of z^-1 from coefficients in powers of z."""
        b = polynomial(num, block, "num") if np.any(num != 0) else np.zeros(1)
        a = polynomial(den, block, "den")
        if b.size > a.size:
            raise ParameterError(
                "the transfer function is not causal (numerator degree above denominator degree)", block=block,
                parameter="num", expected=f"degree <= {a.size - 1}", found=f"degree {b.size - 1}",
            )
        return np.concatenate((np.zeros(a.size - b.size), b)), a
