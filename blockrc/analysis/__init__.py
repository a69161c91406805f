"""Stability analysis: condition (13), linearisation, loop transfer functions.

* :mod:`.spline_plant` -- ``Z{H0 M^d}``, exact (knot values), and its check by simulation.
* :mod:`.loop_function` -- ``L(z) = H(z) Kp z^m Z{H0 M^d}`` of Fig. 3.
* :mod:`.trig_polynomial` -- certified extrema of cosine polynomials.
* :mod:`.condition13` -- condition (13), its margin, the Kp range.
* :mod:`.linearize` -- any continuous, discrete or sampled-data diagram as a python-control ``StateSpace``
  (:mod:`.sampled_data`: the exact discrete equivalent; :mod:`.loop_opening`: loop transfer functions).
* :mod:`.plots` -- Nyquist and decay figures.

The analysis of the paper's arm loop (its nominal loop, lifted map, predicted
convergence and the HTML stability report) is in :mod:`blockrc.paper.analysis`.

``docs/stability.md`` describes the methods.
"""

from .condition13 import Condition13, KpRange, check_condition_13, kp_range
from .linearize import linearize
from .loop_opening import open_loop_at
from .loop_function import LoopFunction

__all__ = ["Condition13", "KpRange", "LoopFunction", "check_condition_13", "kp_range", "linearize", "open_loop_at"]
