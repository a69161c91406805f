"""The leaf block: declarations in the constructor, computation in pure callbacks.

A leaf block declares its ports, states, sample time and parameters when it is
constructed; everything that changes during a run lives in a
:class:`~blockrc.framework.context.Context`, never on the block.

Callbacks all share one signature, python-control's canonical order::

    callback(t, x, u, p) -> value

``t`` is the time [s]; ``x`` a :class:`BlockState` with fields ``continuous`` and
``discrete`` (column vectors); ``u`` the tuple of input values in port order, then
the delayed inputs in declaration order; ``p`` a dict of parameter values. A
*symbolic* block (the default) must write its callbacks with CasADi operations
(``casadi.mtimes``, ``casadi.sin``, ...), so the same callback runs on CasADi
symbols, from which blockrc builds one ``casadi.Function`` per block and fuses the
diagram into one compiled function. A non-symbolic block (``symbolic=False``)
is called with numpy arrays and runs on the interpreted path.
"""

from __future__ import annotations

import re
from abc import ABC, abstractmethod
from typing import Any, Callable, NamedTuple, Optional, Sequence, Union

import numpy as np

from ..errors import BlockDefinitionError, BlockOwnershipError, DiagramError, FrozenBlockError, ParameterError, SampleTimeError, UnknownPortError
from .events import Direction, RunResource, TimeEvent, Witness
from .ports import DelayedInput, InputPort, OutputPort, PortRef, SameAs, Unit
from .sample_time import ConstantSampleTime, Continuous, Inherited, Periodic, SampleTime, TimeLike

_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def check_name(name: str, what: str) -> str:
    """Check that ``name`` is an identifier usable in block paths."""
    if not isinstance(name, str) or not _NAME.match(name):
        raise DiagramError(
            f"invalid {what} name",
            expected="an identifier (letters, digits, underscore; not starting with a digit)",
            found=repr(name),
        )
    return name


class BlockState(NamedTuple):
    """A block's state as seen by its callbacks.

    Attributes
    ----------
    continuous, discrete : column vectors
        The continuous and discrete state.
    resource : object or None
        The handle of the block's run resource (:meth:`LeafBlock.declare_run_resource`).
    fired : vector or None
        In a witness's ``reset``/``update``: 1 for each element of the guard that
        crossed, 0 for the others; otherwise None.
    """

    continuous: Any
    discrete: Any
    resource: Any = None
    fired: Any = None


def as_vector(value: Any, what: str, block: str) -> np.ndarray:
    """Return ``value`` as a 1-D float array, or raise a ParameterError naming it."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ParameterError(f"{what} must be numeric", block=block, found=repr(value)) from exc
    if arr.ndim > 1:
        raise ParameterError(f"{what} must be a scalar or a vector", block=block, found=f"shape {arr.shape}")
    return arr.reshape(-1)


class Block(ABC):
    """Common base of leaf blocks and diagrams: a name and named ports."""

    name: str

    def input(self, name: str) -> PortRef:
        """Reference to the input port ``name`` (for wiring)."""
        if name not in self.input_names:
            raise UnknownPortError(
                "no such input port",
                block=self.name,
                port=name,
                expected=f"one of {list(self.input_names)}",
            )
        return PortRef(self, "in", name)

    def output(self, name: str) -> PortRef:
        """Reference to the output port ``name`` (for wiring)."""
        if name not in self.output_names:
            raise UnknownPortError(
                "no such output port",
                block=self.name,
                port=name,
                expected=f"one of {list(self.output_names)}",
            )
        return PortRef(self, "out", name)

    @property
    @abstractmethod
    def input_names(self) -> tuple[str, ...]:
        """Names of the input ports, in order."""

    @property
    @abstractmethod
    def output_names(self) -> tuple[str, ...]:
        """Names of the output ports, in order."""


class LeafBlock(Block):
    """Base class of every leaf block.

    Subclasses call the ``declare_*`` methods in their constructor, then
    :meth:`_finish` is called by the framework (on first use) to freeze them.

    Parameters
    ----------
    name : str
        Block name, an identifier; unique among its siblings.
    symbolic : bool
        Whether the callbacks accept CasADi symbols (compiled path). Default True.
    """

    def __init__(self, name: str, *, symbolic: bool = True) -> None:
        self.name = check_name(name, "block")
        self.symbolic = symbolic
        self._inputs: list[InputPort] = []
        self._outputs: list[OutputPort] = []
        self._port_views: dict[str, tuple[Any, ...]] = {}  # tuples of the port lists, rebuilt on declare
        self._delayed: list[DelayedInput] = []
        self._parameters: dict[str, np.ndarray] = {}
        self._xc0 = np.zeros(0)
        self._xd0 = np.zeros(0)
        self._derivative: Optional[Callable[..., Any]] = None
        self._update: Optional[Callable[..., Any]] = None
        self._sample_time: SampleTime = Inherited()
        self._witnesses: list[Witness] = []
        self._time_events: list[TimeEvent] = []
        self._resource: Optional[RunResource] = None
        self._owner: Optional[str] = None  # the builder that took the block
        self._owner_token: Optional[object] = None
        self._frozen = False

    # ----------------------------------------------------------- ownership
    def _take(self, builder_name: str, token: object) -> None:
        """Called by :meth:`DiagramBuilder.add`: the block now belongs to that builder."""
        if self._owner is not None and self._owner_token is not token:
            raise BlockOwnershipError(
                "block already belongs to another diagram builder",
                block=self.name, expected="a new block object per diagram",
                found=f"added to {self._owner!r} before", hint="construct a second block instead of reusing this one",
            )
        self._owner, self._owner_token = builder_name, token

    def _freeze(self) -> None:
        """Called when the diagram holding the block is built: declarations close."""
        self._frozen = True

    def _check_open(self, what: str) -> None:
        if getattr(self, "_frozen", False):
            raise FrozenBlockError(
                f"cannot {what}: the block is part of a built diagram and is immutable",
                block=self.name, found=f"owned by diagram {self._owner!r}",
                hint="declare everything in the block's constructor",
            )

    # ----------------------------------------------------------- declarations
    def declare_input(self, name: str, width: Optional[int] = 1, unit: Optional[str] = None) -> InputPort:
        """Declare an input port of ``width`` (None: the source's width) and ``unit`` (e.g. ``"N.m"``)."""
        self._check_open("declare input")
        check_name(name, "port")
        if name in self.input_names:
            raise DiagramError("duplicate input port name", block=self.name, port=name)
        if width is not None:
            width = self._check_width(width, name)
        port = InputPort(name, len(self._inputs), width, unit)
        self._inputs.append(port)
        self._port_views.clear()
        return port

    def declare_output(
        self,
        name: str,
        callback: Callable[..., Any],
        width: Union[int, SameAs] = 1,
        depends_on: Union[str, Sequence[str]] = "all",
        unit: Unit = None,
        state_slice: Optional[slice] = None,
    ) -> OutputPort:
        """Declare an output port computed by ``callback(t, x, u, p)``.

        Parameters
        ----------
        depends_on : "all" or sequence of str
            Input ports (names; ``"name@delay"`` for a delayed read) the output
            depends on directly. ``()`` for no feedthrough.
        unit : str, SameAs, PerSecond, AnyInput or None
            The output's unit (``"rad"``), or ``SameAs("u")`` / ``PerSecond("u")`` /
            ``AnyInput()`` to derive it from the inputs' (``docs/blocks.md``, Units).
        state_slice : slice, optional
            For a periodic block without feedthrough on this output: the entries
            of the block's discrete state the output equals after the block's
            first sample hit (the callback must agree). Sample hits fused into
            one compiled call read these entries instead of calling a
            non-symbolic block's callback (``docs/blocks.md``, Outputs read from
            the state). Checked against the state's size when the diagram is
            built.
        """
        self._check_open("declare output")
        check_name(name, "port")
        if name in self.output_names:
            raise DiagramError("duplicate output port name", block=self.name, port=name)
        if isinstance(width, SameAs):
            if width.input_name not in self.input_names:
                raise UnknownPortError("width refers to an unknown input", block=self.name, port=width.input_name)
        else:
            width = self._check_width(width, name)
        if depends_on == "all":
            deps = tuple(range(len(self._inputs)))
        else:
            if isinstance(depends_on, str):
                depends_on = (depends_on,)
            deps = tuple(self._input_index(n) for n in depends_on)
        if state_slice is not None:
            state_slice = self._check_state_slice(name, state_slice, deps, width)
        port = OutputPort(name, len(self._outputs), width, callback, deps, unit, state_slice)
        self._outputs.append(port)
        self._port_views.clear()
        return port

    def declare_delayed_input(
        self,
        port_name: str,
        delay_s: float,
        initial_history: Optional[Callable[[float], Any]] = None,
        history_breakpoints: Sequence[float] = (),
    ) -> int:
        """Declare that callbacks read ``u(t - delay_s)`` of input ``port_name``.

        Returns the index of the delayed value in the callbacks' ``u`` tuple. It is
        referred to as ``"port_name@delay"`` in ``depends_on``.
        """
        self._check_open("declare delayed input")
        index = self._input_index(port_name)
        delay = float(delay_s)
        if not delay > 0:
            raise ParameterError("delay must be positive", block=self.name, port=port_name, found=delay)
        self._delayed.append(
            DelayedInput(index, delay, initial_history, tuple(float(b) for b in history_breakpoints))
        )
        return len(self._inputs) + len(self._delayed) - 1

    def declare_continuous_state(self, initial: Any, derivative: Callable[..., Any]) -> None:
        """Declare continuous state with initial value and ``derivative(t, x, u, p)``."""
        self._check_open("declare continuous state")
        if isinstance(self._sample_time, Periodic):
            raise BlockDefinitionError("a block is either continuous or periodic", block=self.name)
        self._xc0 = as_vector(initial, "initial continuous state", self.name)
        self._derivative = derivative
        self._sample_time = Continuous()

    def declare_discrete_state(self, initial: Any) -> None:
        """Declare the discrete state's initial value."""
        self._check_open("declare discrete state")
        self._xd0 = as_vector(initial, "initial discrete state", self.name)

    def declare_periodic_update(
        self, period_s: TimeLike, offset_s: TimeLike = 0, update: Optional[Callable[..., Any]] = None
    ) -> None:
        """Make the block periodic; ``update(t, x, u, p)`` returns the next discrete state.

        Outputs of a periodic block are evaluated at its hits and held in between.
        """
        self._check_open("declare periodic update")
        if self._xc0.size:
            raise BlockDefinitionError("a block is either continuous or periodic", block=self.name)
        try:
            self._sample_time = Periodic(period_s, offset_s)
        except SampleTimeError as exc:  # name the block first: the period alone does not say whose it is
            raise SampleTimeError(exc.message, block=self.name, **exc.context) from None
        self._update = update

    def declare_sample_time(self, sample_time: SampleTime) -> None:
        """Set the sample time of a stateless block (Continuous, Inherited, ConstantSampleTime)."""
        self._check_open("declare sample time")
        if not isinstance(sample_time, (Continuous, Inherited, ConstantSampleTime, Periodic)):
            raise BlockDefinitionError("unknown sample time", block=self.name, found=repr(sample_time))
        self._sample_time = sample_time

    def declare_parameter(self, name: str, value: Any) -> None:
        """Declare a numeric parameter (scalar, vector or matrix), tunable per context."""
        self._check_open("declare parameter")
        check_name(name, "parameter")
        try:
            arr = np.array(value, dtype=float)
        except (TypeError, ValueError) as exc:
            raise ParameterError("parameter must be numeric", block=self.name, parameter=name, found=repr(value)) from exc
        if arr.ndim > 2:
            raise ParameterError("parameter must have at most 2 dimensions", block=self.name, parameter=name, found=arr.shape)
        self._parameters[name] = arr

    def declare_witness(
        self,
        name: str,
        guard: Callable[..., Any],
        direction: Union[str, Direction] = "both",
        *,
        width: Union[int, SameAs] = 1,
        reset: Optional[Callable[..., Any]] = None,
        update: Optional[Callable[..., Any]] = None,
    ) -> Witness:
        """Declare a zero-crossing function ``g(t, x, u, p)`` (a state event).

        The scheduler locates each crossing of an element of ``g`` in ``direction``
        (``"rising"``: negative to zero or positive, ``"falling"``, ``"both"``),
        ends the integration there and applies ``reset(t, x, u, p)`` (new
        continuous state) and/or ``update(t, x, u, p)`` (new discrete state), with
        ``x.fired`` marking the elements that crossed. With neither, the crossing
        only ends an integration interval (a corner the solver must not step over).
        Only continuous and inherited blocks may declare witnesses.

        Parameters
        ----------
        name : str
            Unique within the block; used in ``result.events``.
        width : int or SameAs
            Number of elements of ``g`` (``SameAs("u")``: the width of input ``u``).
        """
        self._check_open("declare witness")
        check_name(name, "witness")
        if name in {w.name for w in self._witnesses} | {e.name for e in self._time_events}:
            raise DiagramError("duplicate event name", block=self.name, found=name)
        try:
            direction = Direction(direction)
        except ValueError as exc:
            raise BlockDefinitionError(
                "unknown witness direction", block=self.name, expected="'rising', 'falling' or 'both'", found=repr(direction)
            ) from exc
        if isinstance(width, SameAs):
            if width.input_name not in self.input_names:
                raise UnknownPortError("witness width refers to an unknown input", block=self.name, port=width.input_name)
        else:
            width = self._check_width(width, name)
        for what, cb in (("guard", guard), ("reset", reset), ("update", update)):
            if cb is not None and not callable(cb):
                raise BlockDefinitionError(f"witness {what} must be callable", block=self.name, found=repr(cb))
        witness = Witness(name, guard, direction, width, reset, update)
        self._witnesses.append(witness)
        return witness

    def declare_time_event(
        self,
        name: str,
        next_time: Callable[..., Any],
        *,
        reset: Optional[Callable[..., Any]] = None,
        update: Optional[Callable[..., Any]] = None,
    ) -> TimeEvent:
        """Declare a time event: the block announces its next event instant.

        ``next_time(t, x, p)`` returns the next instant [s] at which ``reset`` and/or
        ``update`` (as for :meth:`declare_witness`) apply, or ``inf`` for none. It
        is called at the start of a run and after every event instant; an instant
        at or before the current time fires at once. The scheduler lands on the
        announced instant exactly (it ends an integration interval there).
        """
        self._check_open("declare time event")
        check_name(name, "time event")
        if name in {w.name for w in self._witnesses} | {e.name for e in self._time_events}:
            raise DiagramError("duplicate event name", block=self.name, found=name)
        for what, cb in (("next_time", next_time), ("reset", reset), ("update", update)):
            if cb is not None and not callable(cb):
                raise BlockDefinitionError(f"time event {what} must be callable", block=self.name, found=repr(cb))
        event = TimeEvent(name, next_time, reset, update)
        self._time_events.append(event)
        return event

    def declare_run_resource(self, open: Callable[[float, dict[str, Any]], Any], close: Optional[Callable[[Any], None]] = None) -> None:
        """Declare something opened once per run (an FMU instance, a file, ...).

        ``open(start_time_s, p)`` is called when a run starts, with the run's
        parameter values of this block; its handle reaches the callbacks as
        ``x.resource``. ``close(handle)`` is called exactly once when the run
        ends, fails or is interrupted. Only non-symbolic blocks can hold resources
        (a CasADi expression cannot call into them).
        """
        self._check_open("declare run resource")
        if self.symbolic:
            raise BlockDefinitionError(
                "a symbolic block cannot hold a run resource", block=self.name,
                hint="construct the block with symbolic=False",
            )
        if self._resource is not None:
            raise BlockDefinitionError("a block holds at most one run resource", block=self.name)
        if not callable(open) or (close is not None and not callable(close)):
            raise BlockDefinitionError("run resource open/close must be callable", block=self.name)
        self._resource = RunResource(open, close)

    # ----------------------------------------------------------- queries
    @property
    def input_names(self) -> tuple[str, ...]:
        return self._view("input_names", lambda: tuple(p.name for p in self._inputs))

    @property
    def output_names(self) -> tuple[str, ...]:
        return self._view("output_names", lambda: tuple(p.name for p in self._outputs))

    @property
    def inputs(self) -> tuple[InputPort, ...]:
        return self._view("inputs", lambda: tuple(self._inputs))

    @property
    def outputs(self) -> tuple[OutputPort, ...]:
        return self._view("outputs", lambda: tuple(self._outputs))

    def _view(self, key: str, make: Any) -> tuple[Any, ...]:
        view = self._port_views.get(key)
        if view is None:
            view = self._port_views[key] = make()
        return view

    @property
    def delayed_inputs(self) -> tuple[DelayedInput, ...]:
        return tuple(self._delayed)

    @property
    def parameters(self) -> dict[str, np.ndarray]:
        """Default parameter values (copies)."""
        return {k: v.copy() for k, v in self._parameters.items()}

    @property
    def sample_time(self) -> SampleTime:
        return self._sample_time

    @property
    def initial_continuous_state(self) -> np.ndarray:
        return self._xc0.copy()

    @property
    def initial_discrete_state(self) -> np.ndarray:
        return self._xd0.copy()

    @property
    def derivative_callback(self) -> Optional[Callable[..., Any]]:
        return self._derivative

    @property
    def update_callback(self) -> Optional[Callable[..., Any]]:
        return self._update

    @property
    def witnesses(self) -> tuple[Witness, ...]:
        """The declared zero-crossing functions."""
        return tuple(self._witnesses)

    @property
    def time_events(self) -> tuple[TimeEvent, ...]:
        """The declared time events."""
        return tuple(self._time_events)

    @property
    def run_resource(self) -> Optional[RunResource]:
        """The declared run resource, if any."""
        return self._resource

    @property
    def is_periodic(self) -> bool:
        return isinstance(self._sample_time, Periodic)

    # ----------------------------------------------------------- helpers
    def _input_index(self, name: str) -> int:
        base, _, tag = name.partition("@")
        names = self.input_names
        if base not in names:
            raise UnknownPortError("no such input port", block=self.name, port=base, expected=f"one of {list(names)}")
        index = names.index(base)
        if not tag:
            return index
        for k, d in enumerate(self._delayed):
            if d.port_index == index:
                return len(self._inputs) + k
        raise UnknownPortError("input has no delayed read declared", block=self.name, port=name)

    def _check_state_slice(self, port: str, state_slice: Any, deps: tuple[int, ...], width: Any) -> slice:
        """A contiguous ``slice(start, stop)`` of the discrete state for an output without feedthrough."""
        ok = (isinstance(state_slice, slice) and state_slice.step in (None, 1)
              and all(isinstance(v, (int, np.integer)) and v >= 0 for v in (state_slice.start, state_slice.stop))
              and state_slice.stop > state_slice.start)
        if not ok:
            raise BlockDefinitionError(
                "state_slice must be a slice(start, stop) of the discrete state", block=self.name, port=port,
                expected="slice(start, stop) with 0 <= start < stop", found=repr(state_slice),
            )
        if deps:
            raise BlockDefinitionError(
                "an output read from the state cannot depend on the inputs", block=self.name, port=port,
                expected="depends_on=()", found=f"depends on {[self._inputs[i].name for i in deps if i < len(self._inputs)]}",
            )
        if isinstance(width, int) and state_slice.stop - state_slice.start != width:
            raise BlockDefinitionError(
                "state_slice has the wrong size", block=self.name, port=port,
                expected=f"{width} entries", found=f"slice({state_slice.start}, {state_slice.stop})",
            )
        return slice(int(state_slice.start), int(state_slice.stop))

    def _check_width(self, width: Any, port: str) -> int:
        if isinstance(width, tuple) and len(width) == 1:
            width = width[0]
        if not isinstance(width, (int, np.integer)) or isinstance(width, bool) or width < 1:
            raise BlockDefinitionError(
                "port width must be a positive integer", block=self.name, port=port, found=repr(width)
            )
        return int(width)

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.name!r})"
