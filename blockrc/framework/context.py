"""The simulation context: every value that changes during a run.

A :class:`Context` holds time, continuous state, discrete state, held outputs of
periodic blocks, parameters and fixed external inputs for one run of one diagram.
The diagram itself never changes, so any number of contexts can run through it,
interleaved or in parallel.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import DiagramError, ParameterError, ShapeMismatchError

if TYPE_CHECKING:
    from .diagram import Diagram


class Context:
    """Run-time values of one simulation of a diagram.

    Parameters
    ----------
    diagram : Diagram
        The (immutable) diagram this context belongs to.
    """

    def __init__(self, diagram: "Diagram") -> None:
        from .diagram import Diagram

        if not isinstance(diagram, Diagram):
            raise DiagramError("a context belongs to a built Diagram", found=type(diagram).__name__)
        self.diagram = diagram
        flat = diagram.flat
        self.time = 0.0
        self._xc = [leaf.block.initial_continuous_state for leaf in flat.leaves]
        self._xd = [leaf.block.initial_discrete_state for leaf in flat.leaves]
        self._params = [leaf.block.parameters for leaf in flat.leaves]
        self._fixed: dict[str, np.ndarray] = {}
        #: The schedule of a run this context was snapshotted from (held outputs,
        #: delay histories, pending events), or None for a fresh start.
        self.run_state: Any = None

    # ------------------------------------------------------------ states
    def get_continuous_state(self, path: str) -> np.ndarray:
        """The continuous state of the leaf at ``path``."""
        return self._xc[self._leaf(path)].copy()

    def set_continuous_state(self, path: str, value: Any) -> None:
        """Set the continuous state of the leaf at ``path`` (same size)."""
        i = self._leaf(path)
        self._xc[i] = self._checked(value, self._xc[i].shape, path, "continuous state")

    def get_discrete_state(self, path: str) -> np.ndarray:
        """The discrete state of the leaf at ``path``."""
        return self._xd[self._leaf(path)].copy()

    def set_discrete_state(self, path: str, value: Any) -> None:
        """Set the discrete state of the leaf at ``path`` (same size)."""
        i = self._leaf(path)
        self._xd[i] = self._checked(value, self._xd[i].shape, path, "discrete state")

    # ------------------------------------------------------------ parameters
    def get_parameter(self, path: str, name: str) -> np.ndarray:
        """The value of parameter ``name`` of the leaf at ``path``."""
        params = self._params[self._leaf(path)]
        if name not in params:
            raise ParameterError("no such parameter", block=path, parameter=name, expected=f"one of {list(params)}")
        return params[name].copy()

    def set_parameter(self, path: str, name: str, value: Any) -> None:
        """Set parameter ``name`` of the leaf at ``path`` (same shape as declared)."""
        params = self._params[self._leaf(path)]
        if name not in params:
            raise ParameterError("no such parameter", block=path, parameter=name, expected=f"one of {list(params)}")
        params[name] = self._checked(value, params[name].shape, path, f"parameter {name!r}")

    # ------------------------------------------------------------ inputs
    def fix_input(self, name: str, value: Any) -> None:
        """Give the top diagram's exported input ``name`` a constant value."""
        ext = self.diagram.flat.external_inputs
        if name not in ext:
            raise DiagramError("no such exported input", block=self.diagram.name, port=name, expected=f"one of {list(ext)}")
        self._fixed[name] = self._checked(value, (ext[name].width,), self.diagram.name, f"input {name!r}")

    def fixed_input(self, name: str) -> np.ndarray:
        """The fixed value of exported input ``name``."""
        if name not in self._fixed:
            raise DiagramError(
                "exported input has no value", block=self.diagram.name, port=name, hint="call context.fix_input(name, value)"
            )
        return self._fixed[name]

    def copy(self) -> "Context":
        """An independent copy (arrays copied; the diagram is shared, it is immutable)."""
        new = Context.__new__(Context)
        new.diagram = self.diagram
        new.time = self.time
        new._xc = [np.array(x, dtype=float) for x in self._xc]
        new._xd = [np.array(x, dtype=float) for x in self._xd]
        new._params = [{k: np.array(v, dtype=float) for k, v in params.items()} for params in self._params]
        new._fixed = {k: np.array(v, dtype=float) for k, v in self._fixed.items()}
        new.run_state = None if self.run_state is None else self.run_state.copy()
        return new

    # ------------------------------------------------------------ helpers
    def _leaf(self, path: str) -> int:
        return self.diagram.flat.leaf(path).index

    @staticmethod
    def _checked(value: Any, shape: tuple[int, ...], path: str, what: str) -> np.ndarray:
        try:
            arr = np.array(value, dtype=float)
        except (TypeError, ValueError) as exc:
            raise ParameterError(f"{what} must be numeric", block=path, found=repr(value)) from exc
        if arr.shape != shape:
            if arr.size == int(np.prod(shape)) and (arr.ndim <= 1 and len(shape) <= 1):
                arr = arr.reshape(shape)
            else:
                raise ShapeMismatchError(f"{what} has the wrong shape", block=path, expected=shape, found=arr.shape)
        return arr
