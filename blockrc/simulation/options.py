"""Simulation options, each field checked for type and range when the options are made."""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, replace
from typing import Any, Optional, Sequence, Union

from ..errors import ParameterError

#: Paths a diagram can be simulated on.
PATHS = ("auto", "compiled", "interpreted")
#: What ``record_nodes`` accepts.
RECORD_NODES = ("auto", "all", "ends")
#: With ``record_nodes="auto"``, a sample period shorter than this fraction of the
#: run (stop time minus start time) is fast: the intervals it bounds are recorded
#: by their two ends.
SHORT_INTERVAL_FRACTION = 1e-3
#: Methods of the compiled path (CVODES; ``rk4`` compiles the whole run), any case.
COMPILED_METHODS = ("bdf", "adams", "rk4")
#: Methods of ``scipy.integrate.solve_ivp`` (the interpreted path), spelled as scipy spells them.
INTERPRETED_METHODS = ("RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA")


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
        for the interpreted path a ``solve_ivp`` method (:data:`INTERPRETED_METHODS`,
        default ``"DOP853"``, or a subclass of ``scipy.integrate.OdeSolver``).
        An unknown name is refused here; with ``path="interpreted"`` only the
        ``solve_ivp`` names (and ``"rk4"``) are accepted.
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
        at most 1 s (``start_up.DEFAULT_MAX_INTERVAL_S``).
    max_steps : int
        Maximum number of integrator steps per interval.
    jit : bool
        Generate C for the fused functions and compile it with gcc (compiled path).
    event_tol_s : float
        Width of the bracket to which a zero crossing is located [s] (scaled by
        ``max(1, |t|)``); the event instant is the bracket's right end.
    max_event_iterations : int
        Event iterations allowed at one instant before
        :class:`~blockrc.errors.EventIterationError` (rule E5).
    zeno_gap_s, zeno_events : float, int
        :class:`~blockrc.errors.ZenoError` is raised when ``zeno_events``
        consecutive state-event instants are each closer than ``zeno_gap_s`` to
        the one before (Zeno behaviour, chattering; rule E6).

    record_nodes : {"auto", "all", "ends"}
        Which points of an integration interval the result keeps: ``"all"``
        its ``nodes`` Chebyshev-Lobatto nodes, ``"ends"`` its two ends (dense
        output between them is then linear). ``"auto"`` (default) keeps the ends
        only where nothing is lost or the interval is short: when no signal
        varies inside the interval (no continuous state and no signal depending
        on time: e.g. a Co-Simulation FMU between its steps), or when a fast
        sample rate bounds it (the diagram's fastest sample period is shorter
        than :data:`SHORT_INTERVAL_FRACTION` of the run and the interval is no
        longer than that period: the samples are dense in time anyway). The
        delay history always uses every node.
    record : sequence of str, optional
        The signals the result keeps: exported outputs or block outputs
        ``path.port``. Default ``None``: every signal. The whole-run path
        (``method="rk4"``) computes only these at the recorded points (and what
        the delay history needs), which makes long runs of large diagrams much
        cheaper; the other paths compute every signal and keep these. Reading
        another signal from the result raises :class:`~blockrc.errors.DiagramError`.

    Raises
    ------
    ParameterError
        A field has the wrong type or is out of range (naming the field):
        tolerances and steps must be finite and positive, ``nodes`` an integer
        >= 2, ``max_steps`` an integer >= 1, ``jit`` a bool.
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
    event_tol_s: float = 1e-12
    max_event_iterations: int = 100
    zeno_gap_s: float = 1e-9
    zeno_events: int = 20
    record_nodes: str = "auto"

    def __post_init__(self) -> None:
        if not isinstance(self.record_nodes, str) or self.record_nodes not in RECORD_NODES:
            raise ParameterError("unknown choice of recorded nodes", parameter="record_nodes",
                                 expected="'auto', 'all' or 'ends'", found=repr(self.record_nodes))
        if self.record is not None:
            names = (self.record,) if isinstance(self.record, str) else tuple(self.record)
            if not names or not all(isinstance(n, str) and n for n in names):
                raise ParameterError(
                    "record must name the signals to keep", parameter="record",
                    expected="None (every signal) or a sequence of signal names ('y', 'plant.y')",
                    found=repr(self.record),
                )
            object.__setattr__(self, "record", names)
        if not isinstance(self.path, str) or self.path not in PATHS:
            raise ParameterError("unknown simulation path", parameter="path", expected="'auto', 'compiled' or 'interpreted'",
                                 found=repr(self.path))
        if not (_is_real(self.rtol) and self.rtol > 0 and _is_real(self.atol) and self.atol > 0):
            raise ParameterError("tolerances must be positive", parameter="rtol, atol", expected="finite numbers > 0",
                                 found=f"rtol={self.rtol!r}, atol={self.atol!r}")
        _check_method(self.method, self.path)
        _check_integer("nodes", self.nodes, 2)
        _check_optional_positive("max_interval_s", self.max_interval_s)
        _check_integer("max_steps", self.max_steps, 1)
        if not isinstance(self.jit, bool):
            raise ParameterError("jit must be True or False", parameter="jit", found=repr(self.jit))
        _check_optional_positive("step_s", self.step_s)
        for key in ("event_tol_s", "zeno_gap_s"):
            value = getattr(self, key)
            if not (_is_real(value) and value > 0):
                raise ParameterError("event tolerances must be finite and positive", parameter=key,
                                     expected="a number > 0 [s]", found=repr(value)[:80])
        _check_integer("max_event_iterations", self.max_event_iterations, 1)
        _check_integer("zeno_events", self.zeno_events, 1)
        if isinstance(self.method, str) and self.method.lower() == "rk4" and self.step_s is None:
            raise ParameterError(
                "method='rk4' needs a positive step", parameter="step_s", expected="step_s > 0 [s]", found=self.step_s,
                hint="e.g. SimulationOptions(method='rk4', step_s=1e-3)",
            )

    def with_(self, **changes: object) -> "SimulationOptions":
        """A copy with some fields changed."""
        return replace(self, **changes)  # type: ignore[arg-type]


def _is_real(value: Any) -> bool:
    """A finite real number (``bool`` is not one; nor is an int beyond the float range)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        return False
    try:
        return math.isfinite(float(value))
    except OverflowError:
        return False


def _check_integer(name: str, value: Any, minimum: int) -> None:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < minimum:
        raise ParameterError(f"{name} must be an integer >= {minimum}", parameter=name,
                             expected=f"int >= {minimum}", found=repr(value))


def _check_optional_positive(name: str, value: Any) -> None:
    if value is not None and not (_is_real(value) and value > 0):
        raise ParameterError(f"{name} must be positive", parameter=name, expected="a finite number > 0 [s], or None",
                             found=repr(value))


def _check_method(method: Any, path: str) -> None:
    """A method the path can use: see :data:`COMPILED_METHODS` and :data:`INTERPRETED_METHODS`."""
    if method is None:
        return
    if isinstance(method, type):
        from scipy.integrate import OdeSolver

        if issubclass(method, OdeSolver) and path == "interpreted":
            return
        raise ParameterError("a solver class is a method of the interpreted path only", parameter="method",
                             expected="a subclass of scipy.integrate.OdeSolver with path='interpreted'",
                             found=f"{method!r} with path={path!r}")
    if not isinstance(method, str):
        raise ParameterError("method must be a name", parameter="method", expected="str or None", found=repr(method))
    if path == "interpreted":
        known = method in INTERPRETED_METHODS or method.lower() == "rk4"
        expected = f"one of {list(INTERPRETED_METHODS)} (scipy.integrate.solve_ivp), or 'rk4'"
    else:
        known = method.lower() in COMPILED_METHODS or method in INTERPRETED_METHODS
        expected = f"one of {list(COMPILED_METHODS)} (compiled path) or {list(INTERPRETED_METHODS)} (interpreted path)"
    if not known:
        close = [m for m in INTERPRETED_METHODS + COMPILED_METHODS if m.lower() == method.lower()]
        raise ParameterError(f"unknown integration method for path={path!r}", parameter="method", expected=expected,
                             found=repr(method), hint=f"did you mean {close[0]!r}?" if close else None)
