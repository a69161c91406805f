"""Per-block evaluation: symbolic expressions and numeric calls.

For a symbolic leaf, each callback is run once on CasADi symbols; the result is a
named ``casadi.Function`` per block path (``"top/sub/leaf:output:y"``), used for
numeric evaluation on the interpreted path and at events. For a non-symbolic leaf
the Python callback is called with numpy arrays.
"""

from __future__ import annotations

import math
from types import MappingProxyType
from typing import Any, Callable, Optional

import casadi as ca
import numpy as np

from ..errors import BlockDefinitionError, BlockrcError, NonFiniteValueError, SymbolicError
from ..framework.block import BlockState
from ..framework.flat import Leaf
from .fast_call import BufferedFunction
from ..framework.layout import Layout
from ..framework.names import identifier


def function_name(path: str, tag: str) -> str:
    """A valid CasADi function name for a block path and a callback tag."""
    return identifier(f"{path}_{tag}", prefix="b_", squeeze=True)


def as_column(value: Any, width: int, leaf: Leaf, what: str) -> Any:
    """Turn a callback's result into a CasADi column of ``width``, or raise."""
    if isinstance(value, (ca.SX, ca.MX, ca.DM)):
        col = ca.vec(value) if value.shape[1] != 1 else value
    elif isinstance(value, (list, tuple)):
        col = ca.vertcat(*[ca.vec(v) if isinstance(v, (ca.SX, ca.MX, ca.DM)) else v for v in value]) if value else ca.DM.zeros(0, 1)
    else:
        arr = np.asarray(value)
        if arr.dtype == object:
            col = ca.vertcat(*arr.reshape(-1).tolist())
        else:
            col = ca.DM(np.asarray(arr, dtype=float).reshape(-1, 1))
    if col.numel() != width:
        raise BlockDefinitionError(
            f"{what} has the wrong size", block=leaf.path, expected=f"{width} values", found=f"{col.numel()} values"
        )
    return col


def quiet_numpy() -> Any:
    """A context in which numpy's floating-point warnings are silent: a run checks
    every value it computes and names the block that produced NaN or inf."""
    return np.errstate(invalid="ignore", divide="ignore", over="ignore")


def all_finite(a: np.ndarray) -> bool:
    """Whether every element of ``a`` is finite (quick for the short vectors of blocks)."""
    if a.size <= 32:
        total = sum(a.ravel().tolist())
        if total - total == 0.0:  # a finite sum: every element is finite
            return True
    return bool(np.isfinite(a).all())


def as_array(value: Any, width: int, leaf: Leaf, what: str) -> np.ndarray:
    """Turn a numeric callback's result into a 1-D float array of ``width``, or raise."""
    if type(value) is np.ndarray and value.dtype == np.float64 and value.ndim == 1 and value.size == width:
        return value
    try:
        arr = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise BlockDefinitionError(f"{what} is not numeric", block=leaf.path, found=repr(value)[:80]) from exc
    if arr.size != width:
        if arr.size == 1:
            return np.full(width, arr[0])
        raise BlockDefinitionError(f"{what} has the wrong size", block=leaf.path, expected=f"{width} values", found=f"{arr.size} values")
    return arr


def _locate(exc: BlockrcError, leaf: Leaf) -> None:
    """Name the leaf by its full path in an error raised inside its callback."""
    if exc.context.get("block") in (None, leaf.block.name):
        exc.context = {"block": leaf.path, **{k: v for k, v in exc.context.items() if k != "block"}}


class LeafSymbols:
    """CasADi symbols standing for one leaf's arguments."""

    def __init__(self, leaf: Leaf, layout: Layout) -> None:
        b = leaf.block
        self.t = ca.SX.sym("t")
        self.xc = ca.SX.sym("xc", b.initial_continuous_state.size)
        self.xd = ca.SX.sym("xd", b.initial_discrete_state.size)
        widths = list(leaf.input_widths) + [leaf.input_widths[d.port_index] for d in b.delayed_inputs]
        self.u = [ca.SX.sym(f"u{i}", w) for i, w in enumerate(widths)]
        self.p = ca.SX.sym("p", layout.params[leaf.index].stop - layout.params[leaf.index].start)
        self.args = [self.t, self.xc, self.xd, *self.u, self.p]


def call_symbolic(
    callback: Callable[..., Any], leaf: Leaf, layout: Layout, t: Any, xc: Any, xd: Any, u: list[Any], p: Any,
    width: int, what: str, fired: Any = None,
) -> Any:
    """Run ``callback`` on CasADi arguments and check the result's size."""
    params = layout.unpack_params(leaf.index, p)
    try:
        value = callback(t, BlockState(xc, xd, None, fired), tuple(u), params)
    except BlockrcError as exc:
        _locate(exc, leaf)
        raise
    except Exception as exc:  # noqa: BLE001 - any failure in user code is reported with its block
        raise SymbolicError(
            f"{what} could not be evaluated on CasADi symbols",
            block=leaf.path,
            found=f"{type(exc).__name__}: {exc}",
            hint="write the callback with casadi operations, or make the block non-symbolic (symbolic=False)",
        ) from exc
    return as_column(value, width, leaf, what)


class NumericLeaf:
    """Numeric evaluation of one leaf's callbacks (per-block CasADi functions or Python)."""

    def __init__(self, leaf: Leaf, layout: Layout) -> None:
        self.leaf = leaf
        self.layout = layout
        b = leaf.block
        self.n_xc = b.initial_continuous_state.size
        self.n_xd = b.initial_discrete_state.size
        self._outputs: list[Callable[..., np.ndarray]] = []
        self._derivative: Optional[Callable[..., np.ndarray]] = None
        self._update: Optional[Callable[..., np.ndarray]] = None
        self._guards: list[Callable[..., np.ndarray]] = []
        #: per witness then per time event: (reset or None, update or None)
        self._actions: list[tuple[Optional[Callable[..., np.ndarray]], Optional[Callable[..., np.ndarray]]]] = []
        self._next_times: list[Callable[..., np.ndarray]] = []
        if b.symbolic:
            self._build_symbolic()
        else:
            self._build_python()

    # ------------------------------------------------------------ building
    def _build_symbolic(self) -> None:
        leaf, layout, b = self.leaf, self.layout, self.leaf.block
        s = LeafSymbols(leaf, layout)
        names = [f"u{i}" for i in range(len(s.u))]
        in_names = ["t", "xc", "xd", *names, "p"]

        def make(cb: Callable[..., Any], width: int, what: str, tag: str, fired_width: int = -1) -> Callable[..., np.ndarray]:
            fired = ca.SX.sym("fired", fired_width) if fired_width >= 0 else None
            expr = call_symbolic(cb, leaf, layout, s.t, s.xc, s.xd, s.u, s.p, width, what, fired)
            args, names = (s.args, in_names) if fired is None else ([*s.args, fired], [*in_names, "fired"])
            try:
                fn = ca.Function(function_name(leaf.path, tag), args, [expr], names, ["y"])
            except RuntimeError as exc:
                raise BlockDefinitionError(
                    f"{what} uses a symbol that is not one of its arguments", block=leaf.path, found=str(exc)[:200]
                ) from exc

            fast = BufferedFunction(fn)

            def call(
                t: float, xc: np.ndarray, xd: np.ndarray, u: list[np.ndarray], p: np.ndarray, res: Any = None,
                fired: Optional[np.ndarray] = None,
            ) -> np.ndarray:
                if fired is None:
                    return fast(t, xc, xd, *u, p)[0].reshape(-1)
                return fast(t, xc, xd, *u, p, fired)[0].reshape(-1)

            call.function = fn  # type: ignore[attr-defined]
            return call

        for port in b.outputs:
            self._outputs.append(make(port.callback, leaf.output_widths[port.index], f"output {port.name!r}", f"output_{port.name}"))
        if b.derivative_callback is not None:
            self._derivative = make(b.derivative_callback, self.n_xc, "derivative", "derivative")
        if b.update_callback is not None:
            self._update = make(b.update_callback, self.n_xd, "update", "update")
        self._build_events(lambda cb, width, what, tag, fw=-1: make(cb, width, what, tag, fw))

    def _build_events(self, make: Callable[..., Callable[..., np.ndarray]]) -> None:
        leaf, b = self.leaf, self.leaf.block
        for k, w in enumerate(b.witnesses):
            width = leaf.witness_widths[k]
            self._guards.append(make(w.guard, width, f"witness {w.name!r}", f"witness_{w.name}"))
            self._actions.append((
                make(w.reset, self.n_xc, f"reset of witness {w.name!r}", f"reset_{w.name}", width) if w.reset else None,
                make(w.update, self.n_xd, f"update of witness {w.name!r}", f"wupdate_{w.name}", width) if w.update else None,
            ))
        for e in b.time_events:
            self._actions.append((
                make(e.reset, self.n_xc, f"reset of time event {e.name!r}", f"treset_{e.name}") if e.reset else None,
                make(e.update, self.n_xd, f"update of time event {e.name!r}", f"tupdate_{e.name}") if e.update else None,
            ))
            nt = e.next_time
            self._next_times.append(
                make(lambda t, x, u, p, nt=nt: nt(t, x, p), 1, f"next_time of time event {e.name!r}", f"next_{e.name}")
            )

    def _build_python(self) -> None:
        leaf, layout, b = self.leaf, self.layout, self.leaf.block

        last: list[Any] = [None, None]  # the parameter vector last unpacked, and its values

        def unpacked(p: np.ndarray) -> Any:
            key = p.tobytes()
            if key != last[0]:
                frozen = np.array(p, dtype=float)
                frozen.flags.writeable = False
                last[0], last[1] = key, MappingProxyType(layout.unpack_params(leaf.index, frozen))
            return last[1]

        def make(cb: Callable[..., Any], width: int, what: str) -> Callable[..., np.ndarray]:
            def call(
                t: float, xc: np.ndarray, xd: np.ndarray, u: list[np.ndarray], p: np.ndarray, res: Any = None,
                fired: Optional[np.ndarray] = None,
            ) -> np.ndarray:
                params = unpacked(p)  # read-only: a callback cannot change what the next call sees
                try:  # (runs silence numpy's floating-point warnings: quiet_numpy)
                    value = cb(t, BlockState(xc, xd, res, fired), u if type(u) is tuple else tuple(u), params)
                except BlockrcError as exc:
                    _locate(exc, leaf)
                    raise
                except Exception as exc:  # noqa: BLE001
                    raise BlockDefinitionError(
                        f"{what} raised an exception", block=leaf.path, time=t, found=f"{type(exc).__name__}: {exc}"
                    ) from exc
                return as_array(value, width, leaf, what)

            return call

        for port in b.outputs:
            self._outputs.append(make(port.callback, leaf.output_widths[port.index], f"output {port.name!r}"))
        if b.derivative_callback is not None:
            self._derivative = make(b.derivative_callback, self.n_xc, "derivative")
        if b.update_callback is not None:
            self._update = make(b.update_callback, self.n_xd, "update")
        self._build_events(lambda cb, width, what, tag, fw=-1: make(cb, width, what))

    # ------------------------------------------------------------ calls
    def output(
        self, j: int, t: float, xc: np.ndarray, xd: np.ndarray, u: list[np.ndarray], p: np.ndarray, res: Any = None
    ) -> np.ndarray:
        y = self._outputs[j](t, xc, xd, u, p, res)
        if not all_finite(y):
            port = self.leaf.block.outputs[j].name
            raise NonFiniteValueError(
                "block output is not finite", block=self.leaf.path, port=port, time=t, found=y,
                hint="check the block's inputs and parameters at this time",
            )
        return y

    def derivative(
        self, t: float, xc: np.ndarray, xd: np.ndarray, u: list[np.ndarray], p: np.ndarray, res: Any = None
    ) -> np.ndarray:
        assert self._derivative is not None
        d = self._derivative(t, xc, xd, u, p, res)
        if not all_finite(d):
            raise NonFiniteValueError(
                "state derivative is not finite", block=self.leaf.path, time=t, found=d,
                hint="check the block's inputs and parameters at this time",
            )
        return d

    def update(
        self, t: float, xc: np.ndarray, xd: np.ndarray, u: list[np.ndarray], p: np.ndarray, res: Any = None
    ) -> np.ndarray:
        if self._update is None:
            return xd
        xd_new = self._update(t, xc, xd, u, p, res)
        if not all_finite(xd_new):
            raise NonFiniteValueError("discrete update is not finite", block=self.leaf.path, time=t, found=xd_new)
        return xd_new

    def guard(self, k: int, t: float, xc: np.ndarray, xd: np.ndarray, u: list[np.ndarray], p: np.ndarray, res: Any = None) -> np.ndarray:
        """Values of witness ``k``'s guard."""
        g = self._guards[k](t, xc, xd, u, p, res)
        if not all_finite(g):
            name = self.leaf.block.witnesses[k].name
            raise NonFiniteValueError("witness value is not finite", block=self.leaf.path, found=f"{name}: {g}", time=t)
        return g

    def act(
        self, k: int, t: float, xc: np.ndarray, xd: np.ndarray, u: list[np.ndarray], p: np.ndarray, res: Any = None,
        fired: Optional[np.ndarray] = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Apply action ``k`` (witnesses first, then time events): the new (xc, xd)."""
        reset, update = self._actions[k]
        new_xc = reset(t, xc, xd, u, p, res, fired) if reset is not None else xc
        new_xd = update(t, xc, xd, u, p, res, fired) if update is not None else xd
        for what, v in (("reset", new_xc), ("update", new_xd)):
            if not all_finite(v):
                raise NonFiniteValueError(f"event {what} is not finite", block=self.leaf.path, time=t, found=v)
        return new_xc, new_xd

    def next_time(self, k: int, t: float, xc: np.ndarray, xd: np.ndarray, p: np.ndarray, res: Any = None) -> float:
        """The next instant announced by time event ``k``."""
        leaf = self.leaf
        u = [np.zeros(w) for w in leaf.input_widths] + [
            np.zeros(leaf.input_widths[d.port_index]) for d in leaf.block.delayed_inputs
        ]
        value = self._next_times[k](t, xc, xd, u, p, res)
        nxt = float(value[0])
        if np.isnan(nxt):
            name = self.leaf.block.time_events[k].name
            raise NonFiniteValueError("announced event time is NaN", block=self.leaf.path, found=name, time=t)
        return nxt

    @property
    def has_derivative(self) -> bool:
        return self._derivative is not None
