"""The blockrc error family.

Every error raised by blockrc derives from :class:`BlockrcError` and also from the
fitting built-in exception (``ValueError``, ``TypeError``, ...), so callers can catch
either. Each error carries keyword context (block path, port, expected, found, time,
...) that ``__str__`` appends to the message, one ``key: value`` per line.
"""

from __future__ import annotations

from typing import Any


class BlockrcError(Exception):
    """Base class of all blockrc errors.

    Parameters
    ----------
    message : str
        What went wrong, in one sentence.
    **context
        Named facts that locate the problem (``block``, ``port``, ``expected``,
        ``found``, ``time``, ``hint``, ...). ``None`` values are left out.
    """

    def __init__(self, message: str, **context: Any) -> None:
        super().__init__(message)
        self.message = message
        self.context = {k: v for k, v in context.items() if v is not None}

    def __str__(self) -> str:
        lines = [self.message]
        for key, value in self.context.items():
            lines.append(f"  {key}: {value}")
        return "\n".join(lines)


class DiagramError(BlockrcError, ValueError):
    """A diagram is wired wrongly (unknown port, fan-in, unconnected input, ...)."""


class DuplicateNameError(DiagramError):
    """Two blocks or ports of one diagram share a name."""


class UnknownPortError(DiagramError, KeyError):
    """A port name does not exist on the block."""

    def __str__(self) -> str:  # KeyError would quote the message otherwise
        return BlockrcError.__str__(self)


class UnconnectedInputError(DiagramError):
    """An input port has no source."""


class FanInError(DiagramError):
    """An input port was given two sources."""


class ShapeMismatchError(DiagramError):
    """A signal's width differs from the port's declared width."""


class AlgebraicLoopError(DiagramError):
    """Direct-feedthrough ports form a cycle."""


class SampleTimeError(BlockrcError, ValueError):
    """A sample time is invalid (non-positive period, offset outside [0, period))."""


class ParameterError(BlockrcError, ValueError):
    """A block parameter has the wrong shape, type or value."""


class ModelFileError(BlockrcError, ValueError):
    """A model file is missing, fails to load, or its ``build()`` is unusable."""


class ModelOptionError(BlockrcError, ValueError):
    """An option for a model file's ``build()`` is unknown, given twice or has a bad value."""


class BlockDefinitionError(BlockrcError, TypeError):
    """A block declares or computes something inconsistent with its declarations."""


class BlockOwnershipError(DiagramError):
    """A leaf block was added to a second diagram builder."""


class FrozenBlockError(BlockDefinitionError):
    """A ``declare_*`` method was called on a block of a built diagram."""


class SymbolicError(BlockrcError, TypeError):
    """A block's callback could not be evaluated on CasADi symbols."""


class SimulationError(BlockrcError, RuntimeError):
    """A simulation failed (NaN from a block, solver failure, ...).

    The attribute ``partial_result`` holds the results computed up to the failure
    when there are any, so nothing already simulated is lost.
    """

    partial_result: Any = None


class NonFiniteValueError(SimulationError, ArithmeticError):
    """A block produced NaN or infinity."""


class SolverError(SimulationError):
    """The integrator failed to advance."""


class EventError(SimulationError):
    """State or time events could not be handled."""


class ZenoError(EventError):
    """Events accumulate: ever shorter gaps between state events (Zeno behaviour,
    chattering). Raised at the time it happens, never a hang."""


class EventIterationError(EventError):
    """Events at one instant did not settle after the allowed number of iterations."""


class FmuError(BlockrcError, RuntimeError):
    """An FMU could not be loaded or returned an error status."""

    partial_result: Any = None


class SimulationTerminated(BlockrcError):
    """A block asks to end the run early, at ``time`` (not a failure).

    Raised from a block's callback -- e.g. by an FMU block whose FMU asked to
    terminate (FMI ``terminateSimulation``) -- with context ``block`` and
    ``time`` [s], the instant the run ends (at or after the instant being
    evaluated). The scheduler catches it and ends the run at ``time``: it
    records the values of that instant (as at a stop time, S7) and returns the
    result, with no further events. The block issues a
    :class:`SimulationWarning` before raising, so the early end is never silent.

    Attributes
    ----------
    time : float
        When the run ends [s].
    """

    def __init__(self, message: str, *, time: float, **context: Any) -> None:
        super().__init__(message, time=time, **context)
        self.time = float(time)


class SimulationWarning(UserWarning):
    """Something in a run the user should know about, that is not an error
    (a component ended the run early, a result file will be very large, ...)."""
