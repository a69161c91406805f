"""Simulation options, each field checked for type and range when the options are made."""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, fields, replace
from typing import Any, Optional, Sequence, Union

from ..deprecation import warn_deprecated
from ..errors import ParameterError

#: Engines a diagram can be simulated on.
ENGINES = ("auto", "compiled", "interpreted")
#: What ``record_nodes`` accepts.
RECORD_NODES = ("auto", "all", "ends")
#: With ``record_nodes="auto"``, a sample period under this fraction of the longest
#: integration interval is fast: the intervals it bounds are recorded by their ends.
FAST_RATE_FRACTION = 0.01
#: Methods of the compiled engine (CVODES; ``rk4`` with ``whole_run=True``), any case.
COMPILED_METHODS = ("bdf", "adams", "rk4")
#: Methods of ``scipy.integrate.solve_ivp`` (the interpreted path), spelled as scipy spells them.
INTERPRETED_METHODS = ("RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA")


@dataclass(frozen=True, init=False)
class SimulationOptions:
    """How a diagram is simulated.

    Parameters
    ----------
    rtol, atol : float
        Relative and absolute tolerance of the variable-step integrator.
    engine : {"auto", "compiled", "interpreted"}
        ``"compiled"`` fuses the continuous part into one CasADi function and
        integrates it with CVODES (no Python per step); ``"interpreted"`` evaluates
        block by block in Python under scipy's ``solve_ivp``. ``"auto"`` picks
        compiled whenever every non-periodic block is symbolic. The result names
        the engine that ran (``SimulationResult.engine``). (Formerly ``path``:
        ``path=`` still works for one release, with a ``DeprecationWarning``.)
    method : str, optional
        Integrator: for the compiled engine ``"bdf"`` (default) or ``"adams"``
        (CVODES, variable step to ``rtol``/``atol``); for the interpreted engine a
        ``solve_ivp`` method (:data:`INTERPRETED_METHODS`, default ``"DOP853"``, or
        a subclass of ``scipy.integrate.OdeSolver``); ``"rk4"`` (classical
        Runge-Kutta with a fixed step of at most ``step_s``) with ``whole_run``.
        An unknown name is refused here; with ``engine="interpreted"`` only the
        ``solve_ivp`` names are accepted.
    whole_run : bool
        Compile the whole run, from its start to its stop time, into one function
        (see :mod:`blockrc.simulation.unrolled`): fixed RK4 steps of at most
        ``step_s``, every event instant known before the run, only symbolic
        blocks; ``method`` is ``"rk4"``. Default False: the scheduler runs interval
        by interval. (``method="rk4"`` alone still selects it for one release,
        with a ``DeprecationWarning``.)
    step_s : float, optional
        Largest step of the whole run [s] (required with ``whole_run``). The steps land on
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
        sample rate bounds it (a period under :data:`FAST_RATE_FRACTION` of the
        longest interval ``max_interval_s``, and the interval no longer than
        that period: the samples are dense in time anyway). The
        delay history always uses every node.
    record : sequence of str, optional
        The signals the result keeps: exported outputs or block outputs
        ``path.port``. Default ``None``: every signal. The whole run
        (``whole_run=True``) computes only these at the recorded points (and what
        the delay history needs), which makes long runs of large diagrams much
        cheaper; the other paths compute every signal and keep these. Reading
        another signal from the result raises :class:`~blockrc.errors.DiagramError`.

    Raises
    ------
    ParameterError
        A field has the wrong type or is out of range (naming the field):
        tolerances and steps must be finite and positive, ``nodes`` an integer
        >= 2, ``max_steps`` an integer >= 1, ``jit`` and ``whole_run`` bools.
    """

    rtol: float = 1e-8
    atol: float = 1e-10
    engine: str = "auto"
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
    whole_run: bool = False
    record_nodes: str = "auto"

    def __init__(
        self, rtol: float = 1e-8, atol: float = 1e-10, engine: str = "auto", method: Optional[str] = None,
        nodes: int = 17, max_interval_s: Optional[float] = None, max_steps: int = 100_000, jit: bool = False,
        step_s: Optional[float] = None, record: Optional[Union[tuple[str, ...], Sequence[str]]] = None,
        event_tol_s: float = 1e-12, max_event_iterations: int = 100, zeno_gap_s: float = 1e-9,
        zeno_events: int = 20, whole_run: bool = False, record_nodes: str = "auto", *,
        path: Optional[str] = None,
    ) -> None:
        if path is not None:
            warn_deprecated("SimulationOptions(path=...)", "SimulationOptions(engine=...)")
            engine = path
        values = dict(rtol=rtol, atol=atol, engine=engine, method=method, nodes=nodes, max_interval_s=max_interval_s,
                      max_steps=max_steps, jit=jit, step_s=step_s, record=record, event_tol_s=event_tol_s,
                      max_event_iterations=max_event_iterations, zeno_gap_s=zeno_gap_s, zeno_events=zeno_events,
                      whole_run=whole_run, record_nodes=record_nodes)
        for name, value in values.items():
            object.__setattr__(self, name, value)
        self.__post_init__()

    @property
    def path(self) -> str:
        """Deprecated name of :attr:`engine`."""
        warn_deprecated("SimulationOptions.path", "SimulationOptions.engine")
        return self.engine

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
        if not isinstance(self.engine, str) or self.engine not in ENGINES:
            raise ParameterError("unknown simulation engine", parameter="engine",
                                 expected="'auto', 'compiled' or 'interpreted'", found=repr(self.engine))
        if not (_is_real(self.rtol) and self.rtol > 0 and _is_real(self.atol) and self.atol > 0):
            raise ParameterError("tolerances must be positive", parameter="rtol, atol", expected="finite numbers > 0",
                                 found=f"rtol={self.rtol!r}, atol={self.atol!r}")
        _check_whole_run(self)
        _check_method(self.method, self.engine)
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
        if self.whole_run and self.step_s is None:
            raise ParameterError(
                "the whole run (method='rk4') needs a positive step", parameter="step_s", expected="step_s > 0 [s]",
                found=self.step_s, hint="e.g. SimulationOptions(whole_run=True, step_s=1e-3)",
            )

    def with_(self, **changes: Any) -> "SimulationOptions":
        """A copy with some fields changed (``path=`` is the deprecated name of ``engine=``)."""
        if "path" in changes:
            warn_deprecated("SimulationOptions.with_(path=...)", "SimulationOptions.with_(engine=...)")
            changes["engine"] = changes.pop("path")
        unknown = sorted(set(changes) - {f.name for f in fields(self)})
        if unknown:
            raise TypeError(f"SimulationOptions has no field {unknown[0]!r}")
        return replace(self, **changes)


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


def _check_whole_run(options: SimulationOptions) -> None:
    """``whole_run`` is a bool and goes with ``method="rk4"`` (``method="rk4"`` alone: deprecated)."""
    if not isinstance(options.whole_run, bool):
        raise ParameterError("whole_run must be True or False", parameter="whole_run", found=repr(options.whole_run))
    rk4 = isinstance(options.method, str) and options.method.lower() == "rk4"
    if options.whole_run:
        if options.method is None:
            object.__setattr__(options, "method", "rk4")
        elif not rk4:
            raise ParameterError(
                "the whole run is compiled with fixed RK4 steps only", parameter="method", expected="'rk4' or None",
                found=repr(options.method), hint="drop whole_run=True to integrate interval by interval",
            )
        if options.engine == "interpreted":
            raise ParameterError("the whole run is compiled: it has no interpreted engine", parameter="engine",
                                 expected="'auto' or 'compiled' with whole_run=True", found=repr(options.engine))
    elif rk4:
        warn_deprecated("SimulationOptions(method='rk4') without whole_run=True",
                        "SimulationOptions(whole_run=True, step_s=...)", stacklevel=5)
        object.__setattr__(options, "whole_run", True)


def _check_method(method: Any, path: str) -> None:
    """A method the engine can use: see :data:`COMPILED_METHODS` and :data:`INTERPRETED_METHODS`."""
    if method is None:
        return
    if isinstance(method, type):
        from scipy.integrate import OdeSolver

        if issubclass(method, OdeSolver) and path == "interpreted":
            return
        raise ParameterError("a solver class is a method of the interpreted engine only", parameter="method",
                             expected="a subclass of scipy.integrate.OdeSolver with engine='interpreted'",
                             found=f"{method!r} with engine={path!r}")
    if not isinstance(method, str):
        raise ParameterError("method must be a name", parameter="method", expected="str or None", found=repr(method))
    if path == "interpreted":
        known = method in INTERPRETED_METHODS
        expected = f"one of {list(INTERPRETED_METHODS)} (scipy.integrate.solve_ivp)"
    else:
        known = method.lower() in COMPILED_METHODS or method in INTERPRETED_METHODS
        expected = f"one of {list(COMPILED_METHODS)} (compiled engine) or {list(INTERPRETED_METHODS)} (interpreted engine)"
    if not known:
        close = [m for m in INTERPRETED_METHODS + COMPILED_METHODS if m.lower() == method.lower()]
        raise ParameterError(f"unknown integration method for engine={path!r}", parameter="method", expected=expected,
                             found=repr(method), hint=f"did you mean {close[0]!r}?" if close else None)
