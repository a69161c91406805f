"""Parameter checks shared by the blocks, the subsystems, the splines and the analysis.

Every helper raises a :class:`~blockrc.errors.ParameterError` (or a
:class:`~blockrc.errors.ShapeMismatchError` for a signal whose inferred width
does not fit) naming the block (``block``; ``None`` for a function that belongs
to no block), the parameter, what was expected and what was found. Whatever the value -- any type, NaN, infinity, a number beyond the float
range, a ragged list, an array of any shape -- the helpers raise nothing else
(pinned by ``tests/test_bad_input_properties.py``). Sizes are bounded
(:data:`MAX_COUNT`, :data:`MAX_PORTS`, :data:`MAX_STATE`), so that a typo such as
``width=10**9`` is an error at once, not an hour of allocation.
"""

from __future__ import annotations

import numbers
import warnings
from typing import Any, Callable, Optional, Sequence

import numpy as np

from ..errors import ParameterError, ShapeMismatchError

_ComplexWarning = getattr(np, "exceptions", np).ComplexWarning

#: Largest count a block takes (a width, a number of samples or taps).
MAX_COUNT = 1_000_000
#: Largest number of ports of one block.
MAX_PORTS = 1_000
#: Largest state (or stored history) of one block, in numbers.
MAX_STATE = 10_000_000


def check_int(value: Any, block: Optional[str], parameter: str, minimum: int, maximum: int = MAX_COUNT) -> int:
    """Return ``value`` as an int in ``[minimum, maximum]`` (bool refused), or raise."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ParameterError(
            f"{parameter} must be an integer", block=block, parameter=parameter,
            expected=f"int >= {minimum}", found=_short_repr(value),
        )
    number = int(value)
    if number < minimum:
        raise ParameterError(
            f"{parameter} is too small", block=block, parameter=parameter,
            expected=f"int >= {minimum}", found=_short_repr(value),
        )
    if number > maximum:
        raise ParameterError(
            f"{parameter} is too large", block=block, parameter=parameter,
            expected=f"int <= {maximum}", found=_short_repr(value),
        )
    return number


def check_port_count(count: int, block: Optional[str], parameter: str) -> int:
    """``count`` if a block may have that many ports (at most :data:`MAX_PORTS`), else raise."""
    if count > MAX_PORTS:
        raise ParameterError(f"{parameter} gives too many ports", block=block, parameter=parameter,
                             expected=f"at most {MAX_PORTS} ports", found=f"{count} ports")
    return count


def check_state_size(size: int, block: Optional[str], parameter: str) -> int:
    """``size`` if a block may store that many numbers (at most :data:`MAX_STATE`), else raise."""
    if size > MAX_STATE:
        raise ParameterError(f"{parameter} gives a state that is too large", block=block, parameter=parameter,
                             expected=f"at most {MAX_STATE} numbers", found=f"{size} numbers")
    return size


def check_flag(value: Any, block: Optional[str], parameter: str) -> bool:
    """``value`` as a bool (``True``/``False``, or a numpy bool), else raise."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    raise ParameterError(f"{parameter} must be True or False", block=block, parameter=parameter,
                         found=_short_repr(value))


def _short_repr(value: Any) -> str:
    try:
        text = repr(value)
    except Exception:  # noqa: BLE001 - a repr that fails (or an int too long to print) still gets named
        text = f"<{type(value).__name__}>"
    return text if len(text) <= 80 else text[:77] + "..."


def check_optional_width(width: Any, block: Optional[str], parameter: str = "width") -> Optional[int]:
    """``None`` (inferred) or a positive int signal width."""
    return None if width is None else check_int(width, block, parameter, 1)


def check_real(value: Any, block: Optional[str], parameter: str, *, positive: bool = False, finite: bool = True) -> float:
    """Return ``value`` as a float (optionally > 0 and finite), or raise."""
    if isinstance(value, bool):
        raise ParameterError(f"{parameter} must be a number", block=block, parameter=parameter, found=_short_repr(value))
    try:
        number = float(value)
    except (TypeError, ValueError, OverflowError) as exc:
        raise ParameterError(
            f"{parameter} must be a number", block=block, parameter=parameter, found=_short_repr(value)
        ) from exc
    if finite and not np.isfinite(number):
        raise ParameterError(f"{parameter} must be finite", block=block, parameter=parameter, found=number)
    if positive and not number > 0:
        raise ParameterError(
            f"{parameter} must be positive", block=block, parameter=parameter, expected="> 0", found=number
        )
    return number


def real_array(value: Any, block: Optional[str], parameter: str, *, finite: bool = True) -> np.ndarray:
    """``value`` as a float array (any dimension), or raise."""
    try:
        with warnings.catch_warnings():  # a complex value is not silently cut to its real part
            warnings.simplefilter("error", _ComplexWarning)
            arr = np.array(value, dtype=float)
    except (TypeError, ValueError, OverflowError, _ComplexWarning) as exc:
        raise ParameterError(
            f"{parameter} must be numeric", block=block, parameter=parameter, found=_short_repr(value)
        ) from exc
    check_state_size(arr.size, block, parameter)
    if finite and not np.all(np.isfinite(arr)):
        raise ParameterError(f"{parameter} must be finite", block=block, parameter=parameter,
                             found=_short_repr(arr.tolist()))
    return arr


def real_vector(value: Any, block: Optional[str], parameter: str, *, finite: bool = True, nonempty: bool = True) -> np.ndarray:
    """``value`` (scalar or 1-D) as a 1-D float array, or raise."""
    arr = real_array(value, block, parameter, finite=finite)
    if arr.ndim > 1:
        raise ParameterError(
            f"{parameter} must be a scalar or a vector", block=block, parameter=parameter, found=f"shape {arr.shape}"
        )
    arr = arr.reshape(-1)
    if nonempty and arr.size == 0:
        raise ParameterError(f"{parameter} must not be empty", block=block, parameter=parameter, found="[]")
    return arr


def real_matrix(value: Any, block: Optional[str], parameter: str) -> np.ndarray:
    """``value`` (scalar, vector as one row, or matrix) as a 2-D finite float array."""
    arr = real_array(value, block, parameter)
    if arr.ndim > 2:
        raise ParameterError(
            f"{parameter} must be a matrix", block=block, parameter=parameter, found=f"shape {arr.shape}"
        )
    if arr.ndim == 2:
        return arr
    if arr.size == 0:
        return arr.reshape(0, 0)
    return arr.reshape(1, -1)


def check_points(values: Any, block: Optional[str], parameter: str) -> np.ndarray:
    """Cyclic points as a finite float array: shape ``(N,)`` (one channel) or ``(m, N)``, ``N >= 1``."""
    try:
        array = np.array(values, dtype=float)
    except (TypeError, ValueError, OverflowError) as exc:
        raise ParameterError(
            f"{parameter} must be numeric", block=block, parameter=parameter,
            expected="array of shape (m, N) or (N,)", found=_short_repr(values),
        ) from exc
    if array.ndim not in (1, 2) or array.shape[-1] == 0:
        raise ParameterError(
            f"{parameter} has the wrong shape", block=block, parameter=parameter,
            expected="(m, N) or (N,) with N >= 1", found=f"shape {array.shape}",
        )
    if not np.all(np.isfinite(array)):
        raise ParameterError(f"{parameter} must be finite", block=block, parameter=parameter, found="NaN or infinity")
    return array


def broadcast_vectors(values: dict[str, np.ndarray], block: Optional[str], width: Optional[int] = None) -> int:
    """Common width of named vectors (scalars broadcast), or raise a ParameterError."""
    sizes = {n: v.size for n, v in values.items() if v.size != 1}
    if width is not None:
        sizes = {"width": width, **sizes}
    distinct = set(sizes.values())
    if len(distinct) > 1:
        raise ParameterError(
            "vector parameters have different lengths", block=block,
            parameter=", ".join(sizes), expected="equal lengths (or scalars)", found=sizes,
        )
    return distinct.pop() if distinct else 1


def check_signs(signs: Any, block: Optional[str], parameter: str, allowed: str) -> tuple[str, ...]:
    """A string (``"+-"``) or a sequence of one-character operators from ``allowed``."""
    if isinstance(signs, str):
        items = tuple(signs)
    else:
        try:
            items = tuple(signs)
        except TypeError as exc:
            raise ParameterError(
                f"{parameter} must be a string or a list", block=block, parameter=parameter,
                expected=f"characters from {allowed!r}", found=_short_repr(signs),
            ) from exc
    if not items or any(not isinstance(s, str) or s not in allowed or len(s) != 1 for s in items):
        raise ParameterError(
            f"{parameter} must be a non-empty sequence of operators", block=block, parameter=parameter,
            expected=f"characters from {allowed!r}", found=_short_repr(signs),
        )
    check_port_count(len(items), block, parameter)
    return items


def check_same_widths(values: Sequence[Any], block: Optional[str], names: Sequence[str]) -> int:
    """Check that symbolic or numeric inputs share one width (called in callbacks)."""
    widths = {n: int(v.shape[0]) for n, v in zip(names, values)}
    if len(set(widths.values())) > 1:
        raise ShapeMismatchError(
            "all inputs must have the same width", block=block, port=", ".join(names),
            expected="equal widths", found=widths, hint="give the width explicitly, or fix the sources",
        )
    return next(iter(widths.values()))


def check_matrix_shape(matrix: np.ndarray, shape: tuple[int, int], block: Optional[str], parameter: str) -> None:
    """Raise unless ``matrix.shape == shape``."""
    if matrix.shape != shape:
        raise ParameterError(
            f"{parameter} has the wrong shape", block=block, parameter=parameter,
            expected=f"shape {shape}", found=f"shape {matrix.shape}",
        )


def port_widths(widths: Any, block: Optional[str]) -> list[int]:
    """Port widths from a count (that many scalar ports) or a list of widths."""
    if isinstance(widths, numbers.Integral) and not isinstance(widths, bool):
        return [1] * check_port_count(check_int(widths, block, "widths", 1), block, "widths")
    try:
        items = list(widths)
    except TypeError as exc:
        raise ParameterError(
            "widths must be a count or a list of widths", block=block, parameter="widths", found=_short_repr(widths)
        ) from exc
    if not items:
        raise ParameterError("widths must not be empty", block=block, parameter="widths", found="[]")
    check_port_count(len(items), block, "widths")
    return [check_int(w, block, "widths", 1) for w in items]


def signal_width(initial: Any, width: Any, block: Optional[str], parameter: str = "initial") -> tuple[int, np.ndarray]:
    """Width and initial value of a stateful block's signal.

    The width is ``width`` if given (a scalar ``initial`` is broadcast to it),
    else the length of ``initial``.
    """
    value = real_vector(initial, block, parameter)
    w = check_optional_width(width, block)
    if w is None:
        return value.size, value
    if value.size == 1:
        return w, value.repeat(w)
    if value.size != w:
        raise ParameterError(
            f"{parameter} does not match the width", block=block, parameter=parameter,
            expected=f"a scalar or {w} values", found=f"{value.size} values",
        )
    return w, value


def check_history(
    initial_history: Any, history_breakpoints: Any, block: Optional[str]
) -> tuple[Optional[Callable[[float], Any]], tuple[float, ...]]:
    """Validate a delayed input's initial history (callable or None) and breakpoints."""
    if initial_history is not None and not callable(initial_history):
        raise ParameterError(
            "initial_history must be a function of time", block=block, parameter="initial_history",
            expected="callable h(t) giving u(t) for t < 0, or None (zero)", found=repr(initial_history)[:80],
        )
    points = real_vector(history_breakpoints, block, "history_breakpoints", nonempty=False)
    return initial_history, tuple(float(b) for b in np.sort(points))
