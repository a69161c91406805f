"""Simulation options."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Optional, Sequence, Union

from ..errors import ParameterError


@dataclass(frozen=True)
class SimulationOptions:
    """How a diagram is simulated.

    Parameters
    ----------
    rtol, atol : float
        Relative and absolute tolerance of the variable-step integrator.
    path : {"auto", "compiled", "interpreted"}
        ``"compiled"`` fuses the continuous part into one CasADi function and
        integrates it with CVODES (no Python per step); ``"interpreted"`` evaluates
        block by block in Python under scipy's ``solve_ivp``. ``"auto"`` picks
        compiled whenever every non-periodic block is symbolic.
    method : str, optional
        Integrator: for the compiled path ``"bdf"`` (default) or ``"adams"``
        (CVODES, variable step to ``rtol``/``atol``), or ``"rk4"``: classical
        Runge-Kutta with a fixed step of at most ``step_s``, and the whole run
        compiled into one function (see :mod:`blockrc.simulation.unrolled`);
        for the interpreted path any ``solve_ivp`` method (default ``"DOP853"``).
    step_s : float, optional
        Largest step of ``method="rk4"`` [s] (required with it). The steps land on
        every sample instant and recorded node; accuracy is the user's choice here,
        not controlled by ``rtol``/``atol``.
    nodes : int
        Chebyshev-Lobatto nodes per integration interval: the recorded samples,
        the dense output and the delay history are polynomials of degree
        ``nodes - 1`` on each interval.
    max_interval_s : float, optional
        Longest integration interval. Default: the shortest transport delay, and
        at most a twentieth of the run.
    max_steps : int
        Maximum number of integrator steps per interval.
    jit : bool
        Generate C for the fused functions and compile it with gcc (compiled path).
    record : sequence of str, optional
        The signals the result keeps: exported outputs or block outputs
        ``path.port``. Default ``None``: every signal. The whole-run path
        (``method="rk4"``) computes only these at the recorded points (and what
        the delay history needs), which makes long runs of large diagrams much
        cheaper; the other paths compute every signal and keep these. Reading
        another signal from the result raises :class:`~blockrc.errors.DiagramError`.
    """

    rtol: float = 1e-8
    atol: float = 1e-10
    path: str = "auto"
    method: Optional[str] = None
    nodes: int = 17
    max_interval_s: Optional[float] = None
    max_steps: int = 100_000
    jit: bool = False
    step_s: Optional[float] = None
    record: Optional[Union[tuple[str, ...], Sequence[str]]] = None

    def __post_init__(self) -> None:
        if self.record is not None:
            names = (self.record,) if isinstance(self.record, str) else tuple(self.record)
            if not names or not all(isinstance(n, str) and n for n in names):
                raise ParameterError(
                    "record must name the signals to keep", parameter="record",
                    expected="None (every signal) or a sequence of signal names ('y', 'plant.y')",
                    found=repr(self.record),
                )
            object.__setattr__(self, "record", names)
        if self.path not in ("auto", "compiled", "interpreted"):
            raise ParameterError("unknown simulation path", expected="'auto', 'compiled' or 'interpreted'", found=repr(self.path))
        if not (self.rtol > 0 and self.atol > 0):
            raise ParameterError("tolerances must be positive", found=f"rtol={self.rtol}, atol={self.atol}")
        if self.nodes < 2:
            raise ParameterError("nodes must be at least 2", found=self.nodes)
        if self.max_interval_s is not None and not self.max_interval_s > 0:
            raise ParameterError("max_interval_s must be positive", found=self.max_interval_s)
        if self.method == "rk4" and not (self.step_s is not None and self.step_s > 0):
            raise ParameterError(
                "method='rk4' needs a positive step", parameter="step_s", expected="step_s > 0 [s]", found=self.step_s,
                hint="e.g. SimulationOptions(method='rk4', step_s=1e-3)",
            )

    def with_(self, **changes: object) -> "SimulationOptions":
        """A copy with some fields changed."""
        return replace(self, **changes)  # type: ignore[arg-type]
