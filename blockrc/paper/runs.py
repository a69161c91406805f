"""Running the paper's cases: one run, the table of cases, the Fig. 9 sweep."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any, Optional

from ..simulation import SimulationOptions, SimulationResult, simulate
from .case import PaperCase
from .loops import pid_scheme, rc_scheme
from .metrics import CaseMetrics, measure

#: Integrator tolerances of the paper's runs. With the library default (rtol 1e-8)
#: the nominal RC via-point error stalls near 4e-8 at cycle 10; at these it reaches
#: about 2e-9, well inside the 1e-7 rad the reproduction checks ask for, for the same run time.
PAPER_OPTIONS = SimulationOptions(rtol=1e-10, atol=1e-12)
#: The whole run compiled to C (fixed-step RK4, 4 ms): about 1e-9 rad from PAPER_OPTIONS on
#: the case file's runs, and ten times faster once compiled (compiled once per knot span and
#: scheme, cached on disk). ``blockrc sweep --paper-fig9 --fast`` uses it.
FAST_OPTIONS = SimulationOptions(whole_run=True, step_s=4e-3, jit=True, record=("q",))


@dataclass(frozen=True)
class CaseRun:
    """One run: scheme, uncertainty level, seed, knot span, and its metrics."""

    scheme: str
    gamma: float
    seed: int
    T: float
    metrics: CaseMetrics

    def to_dict(self) -> dict[str, Any]:
        m = asdict(self.metrics)
        m["via_error_per_cycle"] = list(m["via_error_per_cycle"])
        return {"scheme": self.scheme, "gamma": self.gamma, "seed": self.seed, "T": self.T, **m}


def build_scheme(case: PaperCase, scheme: str, gamma: float, seed: int, **kwargs: Any) -> Any:
    """The diagram of ``scheme`` ("pid" or "rc") with the controller's model drawn for (gamma, seed)."""
    model = case.plant.with_uncertainty(gamma, seed)
    if scheme == "pid":
        return pid_scheme(case, model, **kwargs)
    if scheme == "rc":
        return rc_scheme(case, model, **kwargs)
    from ..errors import ParameterError

    raise ParameterError("unknown scheme", parameter="scheme", expected="'pid' or 'rc'", found=repr(scheme))


def run_case(
    case: PaperCase, scheme: str, gamma: float, seed: int, options: Optional[SimulationOptions] = None,
    keep_result: bool = False, **kwargs: Any,
) -> tuple[CaseRun, Optional[SimulationResult]]:
    """Simulate one case for ``case.cycles`` cycles and measure it.

    ``options`` defaults to :data:`PAPER_OPTIONS`; ``kwargs`` go to the scheme's
    builder (e.g. ``correction_shift``, ``plant``, ``kp`` for ``"rc"``).
    """
    diagram = build_scheme(case, scheme, gamma, seed, **kwargs)
    result = simulate(diagram, case.cycles * case.period_s, options=options or PAPER_OPTIONS)
    run = CaseRun(scheme, gamma, seed, case.knot_span_s, measure(result, case))
    return run, (result if keep_result else None)
