"""The loop function of the repetitive loop of Fig. 3 (paper Sec. 3).

.. math::

    L(z) = H(z) \\, K_p \\, z^m \\, \\mathcal{Z}\\{H_0(s) M^d(s)\\}
         = K_p \\, H(z) \\, W(z),
    \\qquad W(z) = z^m P(z) = \\sum_{i=-c}^{c} B^d(m + i) z^{-i},

with ``P(z) = sum_j B^d(j) z^-j`` (:mod:`.spline_plant`), ``m = (d + 1) / 2``
and ``c = (d - 1) / 2`` for odd ``d``. ``H(z) = sum_{|i| <= r} h(i) z^-i`` is
the FIR of eq. (3)-(4); its limit ``r -> infinity`` is the exact inverse
``1 / W(z)``, for which ``L(z) = K_p`` identically.

Both ``H`` and ``W`` are symmetric Laurent polynomials, so on the unit circle
``L`` is *real*, a cosine polynomial of degree ``n = r + c`` in
``theta = omega T``:

.. math::

    L(e^{j\\theta}) = \\ell_0 + 2 \\sum_{i=1}^{n} \\ell_i \\cos(i \\theta),
    \\qquad \\ell = K_p \\, (h * w).

Only odd degrees are supported: for even ``d`` the via-points sit at
half-knots and the loop of Fig. 2 is not defined on the knot grid
(:func:`blockrc.systems.repetitive_control.rc_timing` refuses them too).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import control
import numpy as np

from ..framework.checks import check_int, check_real
from ..errors import ParameterError
from ..splines import cyclic_control_points, fir_coefficients, knot_values, via_point_lag
from . import spline_plant


def _odd_degree(degree: int) -> int:
    d = check_int(degree, "loop_function", "degree", 1)
    if d % 2 == 0:
        raise ParameterError(
            "the loop function of Fig. 3 needs an odd spline degree (via-points on knots)",
            parameter="degree", expected="odd degree", found=d,
        )
    return d


def cyclic_inverse_taps(degree: int, n_points: int) -> np.ndarray:
    """Taps ``g(-R..R)`` of the exact cyclic inverse as an N-periodic FIR (``N`` odd).

    These are the taps :func:`~blockrc.systems.repetitive_control.repetitive_control`
    uses with ``r=None``: ``g(i) = sum_k h(i + k N)``, ``R = (N - 1) / 2``.
    """
    n = check_int(n_points, "loop_function", "n_points", 3)
    if n % 2 == 0:
        raise ParameterError("the cyclic inverse as an FIR needs an odd N", parameter="n_points", found=n)
    impulse = np.zeros((1, n))
    impulse[0, 0] = 1.0
    g = cyclic_control_points(impulse, degree)[0]
    half = (n - 1) // 2
    return np.array([g[i % n] for i in range(-half, half + 1)])


@dataclass(frozen=True)
class LoopFunction:
    """``L(z) = K_p H(z) z^m Z{H0 M^d}`` for one degree, FIR and gain.

    Attributes
    ----------
    degree : int
        Spline degree ``d`` (odd).
    kp : float
        Learning gain ``K_p``.
    knot_span_s : float
        ``T`` [s]; ``omega`` ranges over ``[0, pi / T]``.
    taps : ndarray or None
        ``h(-r..r)``; ``None`` is the exact inverse ``H = 1 / W``.
    label : str
        ``"r=4"``, ``"exact"``, ``"cyclic N=9"``.
    """

    degree: int
    kp: float
    knot_span_s: float
    taps: Optional[np.ndarray]
    label: str

    # ------------------------------------------------------------ constructors
    @classmethod
    def truncated(cls, degree: int, r: int, kp: float = 1.0, knot_span_s: float = 0.5) -> "LoopFunction":
        """The FIR of eq. (3) truncated at ``|i| <= r``."""
        d = _odd_degree(degree)
        r = check_int(r, "loop_function", "r", 0)
        return cls(d, check_real(kp, "loop_function", "kp"), _span(knot_span_s), fir_coefficients(d, r), f"r={r}")

    @classmethod
    def exact(cls, degree: int, kp: float = 1.0, knot_span_s: float = 0.5) -> "LoopFunction":
        """The exact inverse ``H = 1 / W`` (the limit ``r -> infinity``)."""
        return cls(_odd_degree(degree), check_real(kp, "loop_function", "kp"), _span(knot_span_s), None, "exact")

    @classmethod
    def cyclic(cls, degree: int, n_points: int, kp: float = 1.0, knot_span_s: float = 0.5) -> "LoopFunction":
        """The exact cyclic inverse for ``N`` via-points, as an N-tap FIR."""
        d = _odd_degree(degree)
        return cls(d, check_real(kp, "loop_function", "kp"), _span(knot_span_s), cyclic_inverse_taps(d, n_points),
                   f"cyclic N={n_points}")

    def with_kp(self, kp: float) -> "LoopFunction":
        """The same loop with another gain."""
        return LoopFunction(self.degree, check_real(kp, "loop_function", "kp"), self.knot_span_s, self.taps, self.label)

    # ------------------------------------------------------------ structure
    @property
    def lag(self) -> int:
        """``m = (d + 1) / 2``."""
        return int(via_point_lag(self.degree))

    @property
    def r(self) -> Optional[int]:
        """Half-length of the FIR (None for the exact inverse)."""
        return None if self.taps is None else (len(self.taps) - 1) // 2

    @property
    def via_weights(self) -> np.ndarray:
        """``w_i = B^d(m + i)``, ``i = -c..c``: the coefficients of ``W(z) = z^m P(z)``."""
        return knot_values(self.degree)

    @property
    def laurent_coefficients(self) -> np.ndarray:
        """``ell_i``, ``i = -n..n``: ``L(z) = sum_i ell_i z^-i`` (exact inverse: ``[K_p]``)."""
        if self.taps is None:
            return np.array([self.kp])
        return self.kp * np.convolve(self.taps, self.via_weights)

    def cosine_coefficients(self, shift: float = 0.0) -> np.ndarray:
        """``a_k`` with ``L(e^{j theta}) - shift = sum_k a_k cos(k theta)``."""
        ell = self.laurent_coefficients
        n = (ell.size - 1) // 2
        a = np.concatenate([[ell[n]], 2.0 * ell[n + 1 :]])
        a[0] -= shift
        return a

    @property
    def unit_gain_cosine_coefficients(self) -> np.ndarray:
        """Cosine coefficients of ``Lambda = L / K_p = H W`` (needs ``K_p != 0``)."""
        if self.kp == 0:
            raise ParameterError("Lambda = L / Kp needs a non-zero Kp", parameter="kp", found=self.kp)
        return self.cosine_coefficients() / self.kp

    # ------------------------------------------------------------ evaluation
    def evaluate(self, omega_rad_s: np.ndarray) -> np.ndarray:
        """``L(e^{j omega T})`` (real) at angular frequencies ``omega`` [rad/s]."""
        theta = np.asarray(omega_rad_s, dtype=float) * self.knot_span_s
        a = self.cosine_coefficients()
        k = np.arange(a.size)
        return np.cos(np.multiply.outer(theta, k)) @ a

    def python_control_response(self, omega_rad_s: np.ndarray) -> np.ndarray:
        """``L(e^{j omega T})`` computed by python-control from ``H``, ``K_p`` and ``P(z)``.

        ``H`` is realised as the causal FIR ``z^-r H(z)``, or for the exact
        inverse as ``1 / W(z) = z^c / N(z)`` with ``N(z) = sum_j B^d(j) z^(d-j)``;
        it is multiplied by :func:`.spline_plant.transfer_function` with
        python-control's algebra, evaluated by ``control.frequency_response``
        and the advance ``z^(m + r)`` (exact: ``z^m``) is applied as
        ``e^{j omega T (m + r)}``. An independent route to the values of
        :meth:`evaluate`.
        """
        T = self.knot_span_s
        plant = spline_plant.transfer_function(self.degree, T)
        if self.taps is None:
            num = np.zeros(self.degree - self.lag + 1)
            num[0] = 1.0
            inverse = control.tf(num, knot_values(self.degree), T)
            advance = self.lag
        else:
            n_taps = self.taps.size
            den = np.zeros(n_taps)
            den[0] = 1.0
            inverse = control.tf(self.taps, den, T)
            advance = self.lag + (n_taps - 1) // 2
        loop = self.kp * inverse * plant
        omega = np.asarray(omega_rad_s, dtype=float)
        response = np.asarray(control.frequency_response(loop, omega).complex).reshape(-1)
        return response * np.exp(1j * omega * T * advance)


def _span(value: float) -> float:
    return check_real(value, "loop_function", "knot_span_s", positive=True)
