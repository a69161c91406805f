"""The numbers the paper leaves open, pinned by the case file."""

from __future__ import annotations

import json
from dataclasses import dataclass, field, replace
from importlib import resources
from typing import Any, Optional

import numpy as np

from ..errors import ParameterError
from ..robots import ArmParameters
from ..splines import cyclic_control_points, fir_control_points, via_point_lag

#: The case file, shipped as package data in ``blockrc/paper/data``.
CASE_FILE = "paper-arm.json"


def load_case() -> dict[str, Any]:
    """Load the case file that pins every number of the paper's run.

    Returns
    -------
    dict
        A fresh copy of ``blockrc/paper/data/paper-arm.json`` (plant
        parameters, controller gains, reference via-points, run settings);
        the numbers of docs/paper.md, "The case".
    """
    text = (resources.files("blockrc.paper") / "data" / CASE_FILE).read_text(encoding="utf-8")
    case: dict[str, Any] = json.loads(text)
    return case


def _case_plant() -> ArmParameters:
    return ArmParameters.from_case(load_case())


@dataclass(frozen=True)
class PaperCase:
    """The paper's reference case (docs/paper.md, "The case"), from the packaged case file.

    Attributes
    ----------
    via_points : ndarray, shape (2, N)
        Cyclic via-points ``q*_k`` [rad].
    knot_span_s : float
        ``T`` [s]; the period is ``tau = N T``.
    degree : int
        Spline degree ``d``.
    fir_r : int
        FIR truncation of the RC scheme.
    cycles : int
        Cycles simulated; the last is measured.
    rc_on_cycle : int
        First cycle (1-based) whose errors feed the internal model.
    kp : float
        Learning gain ``Kp``.
    plant : ArmParameters
        The true arm (with friction).
    sweep_gamma, sweep_T : tuple of float
        The Fig. 9 grid; ``sweep_draws`` random draws per cell.
    """

    via_points: np.ndarray
    knot_span_s: float = 0.5
    degree: int = 3
    fir_r: int = 4
    cycles: int = 10
    rc_on_cycle: int = 5
    kp: float = 1.0
    plant: ArmParameters = field(default_factory=_case_plant)
    sweep_gamma: tuple[float, ...] = ()
    sweep_T: tuple[float, ...] = ()
    sweep_draws: int = 5

    @classmethod
    def from_file(cls, case: Optional[dict[str, Any]] = None) -> "PaperCase":
        """Read the packaged case file (or a dict of the same form)."""
        c = case or load_case()
        ref, runs = c["reference"], c["runs"]
        return cls(
            via_points=np.array(ref["via_points"], dtype=float),
            knot_span_s=float(ref["T"]),
            degree=int(ref["degree"]),
            fir_r=int(ref["fir_r"]),
            cycles=int(runs["cycles"]),
            rc_on_cycle=int(runs["rc_on_from_cycle"]),
            kp=float(runs["Kp"]),
            plant=ArmParameters.from_case(c),
            sweep_gamma=tuple(float(g) for g in runs["sweep"]["gamma"]),
            sweep_T=tuple(float(t) for t in runs["sweep"]["T"]),
            sweep_draws=int(runs["sweep"]["draws"]),
        )

    def with_(self, **changes: Any) -> "PaperCase":
        """A copy with some fields changed (e.g. ``knot_span_s``)."""
        return replace(self, **changes)

    def with_knot_span(self, knot_span_s: float) -> "PaperCase":
        """The same case with another knot span ``T`` [s] (the Fig. 9 sweep).

        The via-points stay; the period becomes ``tau = N T``.
        """
        try:
            T = float(knot_span_s)
        except (TypeError, ValueError) as exc:
            raise ParameterError("knot span must be a number", parameter="knot_span_s", found=repr(knot_span_s)) from exc
        if not (np.isfinite(T) and T > 0):
            raise ParameterError("knot span must be positive", parameter="knot_span_s", expected="T > 0 [s]", found=T)
        return replace(self, knot_span_s=T)

    def without_friction(self) -> "PaperCase":
        """The same case on a frictionless plant (so that the nominal model is exact)."""
        return replace(self, plant=self.plant.without_friction())

    @property
    def n_points(self) -> int:
        return int(self.via_points.shape[1])

    @property
    def period_s(self) -> float:
        """``tau = N T`` [s]."""
        return self.n_points * self.knot_span_s

    @property
    def lag(self) -> int:
        """``m = (d + 1) / 2``."""
        return int(via_point_lag(self.degree))

    @property
    def exact_control_points(self) -> np.ndarray:
        """Control points of the exact interpolating spline, aligned with the via-points."""
        return cyclic_control_points(self.via_points, self.degree)

    @property
    def fir_control_points(self) -> np.ndarray:
        """Control points the FIR (r = fir_r) makes from the via-points."""
        return fir_control_points(self.via_points, self.degree, self.fir_r)

    def hold_sequence(self, control_points: np.ndarray) -> np.ndarray:
        """The generator's hold input per span: column j is ``p_{(j + m) mod N}``."""
        return np.roll(control_points, -self.lag, axis=1)
