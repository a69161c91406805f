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

from ..errors import BlockDefinitionError, DiagramError, ParameterError, SampleTimeError, UnknownPortError
from .ports import DelayedInput, InputPort, OutputPort, PortRef, SameAs
from .sample_time import Constant, Continuous, Inherited, Periodic, SampleTime, TimeLike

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
    """A block's state as seen by its callbacks: continuous and discrete parts."""

    continuous: Any
    discrete: Any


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

    # ----------------------------------------------------------- declarations
    def declare_input(self, name: str, width: Optional[int] = 1) -> InputPort:
        """Declare an input port of ``width`` (None: the source's width)."""
        check_name(name, "port")
        if name in self.input_names:
            raise DiagramError("duplicate input port name", block=self.name, port=name)
        if width is not None:
            width = self._check_width(width, name)
        port = InputPort(name, len(self._inputs), width)
        self._inputs.append(port)
        self._port_views.clear()
        return port

    def declare_output(
        self,
        name: str,
        callback: Callable[..., Any],
        width: Union[int, SameAs] = 1,
        depends_on: Union[str, Sequence[str]] = "all",
    ) -> OutputPort:
        """Declare an output port computed by ``callback(t, x, u, p)``.

        Parameters
        ----------
        depends_on : "all" or sequence of str
            Input ports (names; ``"name@delay"`` for a delayed read) the output
            depends on directly. ``()`` for no feedthrough.
        """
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
        port = OutputPort(name, len(self._outputs), width, callback, deps)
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
        if isinstance(self._sample_time, Periodic):
            raise BlockDefinitionError("a block is either continuous or periodic", block=self.name)
        self._xc0 = as_vector(initial, "initial continuous state", self.name)
        self._derivative = derivative
        self._sample_time = Continuous()

    def declare_discrete_state(self, initial: Any) -> None:
        """Declare the discrete state's initial value."""
        self._xd0 = as_vector(initial, "initial discrete state", self.name)

    def declare_periodic_update(
        self, period_s: TimeLike, offset_s: TimeLike = 0, update: Optional[Callable[..., Any]] = None
    ) -> None:
        """Make the block periodic; ``update(t, x, u, p)`` returns the next discrete state.

        Outputs of a periodic block are evaluated at its hits and held in between.
        """
        if self._xc0.size:
            raise BlockDefinitionError("a block is either continuous or periodic", block=self.name)
        try:
            self._sample_time = Periodic(period_s, offset_s)
        except SampleTimeError as exc:  # name the block first: the period alone does not say whose it is
            raise SampleTimeError(exc.message, block=self.name, **exc.context) from None
        self._update = update

    def declare_sample_time(self, sample_time: SampleTime) -> None:
        """Set the sample time of a stateless block (Continuous, Inherited, Constant)."""
        if not isinstance(sample_time, (Continuous, Inherited, Constant, Periodic)):
            raise BlockDefinitionError("unknown sample time", block=self.name, found=repr(sample_time))
        self._sample_time = sample_time

    def declare_parameter(self, name: str, value: Any) -> None:
        """Declare a numeric parameter (scalar, vector or matrix), tunable per context."""
        check_name(name, "parameter")
        try:
            arr = np.array(value, dtype=float)
        except (TypeError, ValueError) as exc:
            raise ParameterError("parameter must be numeric", block=self.name, parameter=name, found=repr(value)) from exc
        if arr.ndim > 2:
            raise ParameterError("parameter must have at most 2 dimensions", block=self.name, parameter=name, found=arr.shape)
        self._parameters[name] = arr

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
