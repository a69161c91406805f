"""A plain Python function as a block: the escape hatch."""

from __future__ import annotations

import inspect
import numbers
from typing import Any, Callable, Mapping, Optional, Sequence, Union

import numpy as np

from ..errors import BlockDefinitionError, ParameterError
from ..framework.block import LeafBlock, check_name
from ..framework.sample_time import Continuous, TimeLike
from ..framework.checks import check_int, check_port_count, real_array

PortSpec = Union[int, Sequence[int], Mapping[str, int]]


class PythonFunction(LeafBlock):
    """A static map ``y = f(t, u..., **params)`` written in plain Python (numpy).

    Ports
    -----
    inputs : one port ``u`` (``inputs=n``), ports ``u0, u1, ...`` (a list of
        widths) or named ports (a dict of name to width); ``inputs=0`` for none
    outputs : one port ``y`` (``outputs=n``), ports ``y0, y1, ...`` (a list of
        widths) or named ports (a dict of name to width)

    Equations
    ---------
    (y_0, y_1, ...) = f(t, u_0, u_1, ..., **p), no state.

    ``f`` is called with the time [s] as a float, each input as a 1-D float
    array of its declared width (a copy: ``f`` may not change the signals) and
    the parameters as keyword arguments (floats, or arrays for vector and matrix
    parameters). With one output it returns that output; with several, a tuple
    or list in port order or a dict by port name. An output of width n may be
    returned as any array of n elements with at most one non-singleton
    dimension (a scalar for width 1); anything else raises a
    :class:`~blockrc.errors.BlockDefinitionError` naming the block, the output
    port, the time, the expected and the returned shape.

    Feedthrough is declared, not detected: ``feedthrough=True`` (the default)
    makes every output depend on every input; ``False`` on none; a dict gives,
    per output, the inputs it depends on. An input an output does not depend on
    is passed to ``f`` as NaN when that output is computed, so a wrong
    declaration is caught as a non-finite output instead of silently reading a
    stale value.

    Timing: continuous (evaluated at every solver step of the interpreted path)
    by default. With ``period_s`` the block is periodic(period, offset): ``f``
    runs only at its hits, in the event pass, and the outputs are held in
    between; before the first hit the outputs are ``f(t0, 0, ...)``, the
    inputs taken as zero (``docs/semantics.md``, S4).

    The block is not symbolic: a continuous ``PythonFunction`` makes the
    diagram run on the interpreted engine (``engine="compiled"`` is refused); a
    periodic one runs in Python at its events on either path.

    Parameters
    ----------
    name : str
        Block name.
    function : callable
        ``f(t, *inputs, **parameters)``, pure (the same arguments give the same
        result; it may be called more than once per evaluation).
    inputs : int, sequence of int or dict of str to int
        Input ports and their widths. Default 1 (one scalar input ``u``).
    outputs : int, sequence of int or dict of str to int
        Output ports and their widths. Default 1 (one scalar output ``y``).
    feedthrough : bool or dict of str to sequence of str
        Which inputs each output depends on directly. Default True (all).
    parameters : dict of str to array_like, optional
        Tunable numeric parameters (scalar, vector or matrix) with their
        defaults, passed to ``f`` as keyword arguments.
    period_s : float, str or Fraction, optional
        Sample period [s]; makes the block periodic. Default: continuous.
    offset_s : float, str or Fraction
        First hit [s] of a periodic block. Default 0.

    Raises
    ------
    ParameterError
        ``function`` is not callable or does not accept the declared arguments,
        a width is not a positive integer, ``feedthrough`` names an unknown
        port, or a parameter is not numeric.
    DiagramError
        A port or parameter name is not an identifier.
    SampleTimeError
        ``period_s`` is not positive or ``offset_s`` is outside ``[0, period_s)``.
    BlockDefinitionError
        During a run: ``f`` returned a result of the wrong shape or kind (the
        error names the block path, port, time, expected and found), or ``f``
        raised (the original exception is the ``__cause__``).

    Examples
    --------
    >>> import numpy as np
    >>> polar = PythonFunction("polar", lambda t, xy: [np.hypot(*xy), np.arctan2(xy[1], xy[0])],
    ...                        inputs=2, outputs=2)
    >>> polar.input_names, polar.output_names, str(polar.sample_time)
    (('u',), ('y',), 'continuous')
    >>> dead = PythonFunction("dead", lambda t, u, band: np.where(abs(u) < band, 0.0, u),
    ...                       parameters={"band": 0.1}, period_s=0.01)
    >>> str(dead.sample_time), dead.parameters["band"]
    ('periodic(1/100)', array(0.1))
    """

    def __init__(
        self,
        name: str,
        function: Callable[..., Any],
        *,
        inputs: PortSpec = 1,
        outputs: PortSpec = 1,
        feedthrough: Union[bool, Mapping[str, Sequence[str]]] = True,
        parameters: Optional[Mapping[str, Any]] = None,
        period_s: Optional[TimeLike] = None,
        offset_s: TimeLike = 0,
    ) -> None:
        super().__init__(name, symbolic=False)
        if not callable(function):
            raise ParameterError(
                "function must be callable", block=name, parameter="function",
                expected="f(t, *inputs, **parameters)", found=repr(function)[:80],
            )
        self.function = function
        in_ports = _ports(inputs, "u", name, "inputs", allow_none=True)
        out_ports = _ports(outputs, "y", name, "outputs", allow_none=False)
        params = self._declare_parameters(parameters, name)
        _check_signature(function, len(in_ports), params, name)
        depends = _dependencies(feedthrough, list(in_ports), list(out_ports), name)
        for port, width in in_ports.items():
            self.declare_input(port, width)
        if period_s is None:
            if not (isinstance(offset_s, numbers.Real) and offset_s == 0):
                raise ParameterError(
                    "offset_s needs period_s", block=name, parameter="offset_s",
                    expected="0 for a continuous block, or give period_s", found=repr(offset_s)[:80],
                )
            self.declare_sample_time(Continuous())
        else:
            self.declare_periodic_update(period_s, offset_s)
        call = _Evaluator(function, name, list(in_ports.values()), out_ports, list(params))
        for index, (port, width) in enumerate(out_ports.items()):
            used = [list(in_ports).index(n) for n in depends[port]]
            self.declare_output(port, call.output_callback(index, used), width=width, depends_on=tuple(depends[port]))

    def _declare_parameters(self, parameters: Optional[Mapping[str, Any]], block: str) -> dict[str, np.ndarray]:
        if parameters is None:
            return {}
        if not isinstance(parameters, Mapping):
            raise ParameterError(
                "parameters must be a dict of name to value", block=block, parameter="parameters",
                found=type(parameters).__name__,
            )
        for key, value in parameters.items():
            check_name(key, "parameter")
            arr = real_array(value, block, str(key))
            if arr.ndim > 2:
                raise ParameterError(
                    "a parameter must be a scalar, vector or matrix", block=block, parameter=key,
                    found=f"shape {arr.shape}",
                )
            self.declare_parameter(key, arr)
        return self.parameters


class _Evaluator:
    """Calls the user function and checks what it returns (one-entry memo).

    Several output ports with the same inputs share one call of ``f`` per
    evaluation: the last arguments and result are remembered. ``f`` is pure, so
    this changes nothing but the number of calls.
    """

    def __init__(
        self, function: Callable[..., Any], block: str, in_widths: list[int], outputs: dict[str, int],
        param_names: list[str],
    ) -> None:
        self.function = function
        self.block = block
        self.in_widths = in_widths
        self.outputs = outputs
        self.param_names = param_names
        self._last: Optional[tuple[tuple[Any, ...], Any]] = None  # (arguments, result), replaced at once

    def output_callback(self, index: int, used: list[int]) -> Callable[..., np.ndarray]:
        port = list(self.outputs)[index]
        width = self.outputs[port]

        def output(t: Any, x: Any, u: Any, p: Any) -> np.ndarray:
            args = [
                np.array(u[i], dtype=float).reshape(-1) if i in used else np.full(w, np.nan)
                for i, w in enumerate(self.in_widths)
            ]
            kwargs = {k: _parameter_value(p[k]) for k in self.param_names}
            result = self._call(float(t), args, kwargs)
            return _as_output(_pick(result, index, port, list(self.outputs), self.block, t), width, port, self.block, t)

        return output

    def _call(self, t: float, args: list[np.ndarray], kwargs: dict[str, Any]) -> Any:
        key = (t, *(a.tobytes() for a in args), *(np.asarray(v).tobytes() for v in kwargs.values()))
        last = self._last
        if last is not None and last[0] == key:
            return last[1]
        value = self.function(t, *args, **kwargs)
        self._last = (key, value)
        return value


def _parameter_value(value: Any) -> Any:
    arr = np.array(value, dtype=float)
    return float(arr) if arr.ndim == 0 else arr


def _pick(result: Any, index: int, port: str, names: list[str], block: str, t: Any) -> Any:
    """The value of output ``index`` from what ``f`` returned."""
    if len(names) == 1:
        return result
    if isinstance(result, Mapping):
        missing = [n for n in names if n not in result]
        if missing:
            raise BlockDefinitionError(
                "the function's result lacks output ports", block=block, port=", ".join(missing), time=t,
                expected=f"a dict with keys {names}", found=f"keys {list(result)}",
            )
        return result[port]
    if isinstance(result, (tuple, list)) and len(result) == len(names):
        return result[index]
    found = f"{type(result).__name__} of length {len(result)}" if isinstance(result, (tuple, list)) else type(result).__name__
    raise BlockDefinitionError(
        "the function must return one value per output port", block=block, port=port, time=t,
        expected=f"a tuple/list of {len(names)} values (ports {names}) or a dict by port name", found=found,
    )


def _as_output(value: Any, width: int, port: str, block: str, t: Any) -> np.ndarray:
    """``value`` as a 1-D float array of ``width``, or a BlockDefinitionError."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise BlockDefinitionError(
            "the function returned a non-numeric value", block=block, port=port, time=t,
            expected=f"{width} numbers", found=repr(value)[:80],
        ) from exc
    if arr.size != width or sum(n > 1 for n in arr.shape) > 1:
        expected = "a scalar" if width == 1 else f"an array of {width} elements, shape ({width},)"
        raise BlockDefinitionError(
            "the function returned an output of the wrong shape", block=block, port=port, time=t,
            expected=expected, found=f"shape {arr.shape}",
            hint="return one value per element of the output port's declared width",
        )
    return arr.reshape(-1)


def _ports(spec: Any, base: str, block: str, parameter: str, *, allow_none: bool) -> dict[str, int]:
    """Port names and widths from a width, a list of widths or a dict."""
    if isinstance(spec, (Mapping, list, tuple)):
        check_port_count(len(spec), block, parameter)
    if isinstance(spec, Mapping):
        ports = {}
        for key, width in spec.items():
            check_name(key, "port")
            ports[key] = check_int(width, block, f"{parameter}[{key!r}]", 1)
        if not ports and not allow_none:
            raise ParameterError(f"{parameter} must not be empty", block=block, parameter=parameter, found={})
        return ports
    if isinstance(spec, numbers.Integral) and not isinstance(spec, bool):
        if spec == 0 and allow_none:
            return {}
        return {base: check_int(spec, block, parameter, 1)}
    if isinstance(spec, (list, tuple)):
        if not spec and not allow_none:
            raise ParameterError(f"{parameter} must not be empty", block=block, parameter=parameter, found=[])
        return {f"{base}{i}": check_int(w, block, parameter, 1) for i, w in enumerate(spec)}
    raise ParameterError(
        f"{parameter} must be a width, a list of widths or a dict of port name to width", block=block,
        parameter=parameter, found=repr(spec)[:80],
    )


def _dependencies(
    feedthrough: Any, inputs: list[str], outputs: list[str], block: str
) -> dict[str, tuple[str, ...]]:
    """The inputs each output depends on directly."""
    if isinstance(feedthrough, bool):
        return {o: tuple(inputs) if feedthrough else () for o in outputs}
    if not isinstance(feedthrough, Mapping):
        raise ParameterError(
            "feedthrough must be True, False or a dict of output to input names", block=block,
            parameter="feedthrough", found=repr(feedthrough)[:80],
        )
    unknown = [o for o in feedthrough if o not in outputs]
    if unknown:
        raise ParameterError(
            "feedthrough names an unknown output port", block=block, parameter="feedthrough",
            expected=f"outputs among {outputs}", found=unknown,
        )
    result = {}
    for o in outputs:
        names = feedthrough.get(o, ())
        names = (names,) if isinstance(names, str) else tuple(names)
        bad = [n for n in names if n not in inputs]
        if bad:
            raise ParameterError(
                "feedthrough names an unknown input port", block=block, parameter=f"feedthrough[{o!r}]",
                expected=f"inputs among {inputs}", found=bad,
            )
        result[o] = tuple(n for n in inputs if n in names)
    return result


def _check_signature(function: Callable[..., Any], n_inputs: int, params: Mapping[str, Any], block: str) -> None:
    """Raise unless ``function(t, *inputs, **params)`` binds (when inspectable)."""
    try:
        signature = inspect.signature(function)
    except (TypeError, ValueError):  # builtins without a signature: checked at the first call
        return
    try:
        signature.bind(0.0, *([None] * n_inputs), **{k: None for k in params})
    except TypeError as exc:
        names = ", ".join(["t", *[f"input{i}" for i in range(n_inputs)], *[f"{k}=..." for k in params]])
        raise ParameterError(
            "the function does not accept the block's arguments", block=block, parameter="function",
            expected=f"f({names})", found=f"f{signature}: {exc}",
        ) from exc
