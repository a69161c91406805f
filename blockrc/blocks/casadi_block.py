"""A block defined by CasADi expressions or a casadi.Function."""

from __future__ import annotations

import re
from typing import Any, Mapping, Optional, Union

import casadi as ca
import numpy as np

from ..errors import ParameterError, SymbolicError
from ..framework.block import LeafBlock
from ..framework.sample_time import Continuous, Inherited
from ._lti import initial_state

Symbolic = Union[ca.SX, ca.MX]
_DEFAULT_NAME = re.compile(r"^[io]\d+$")


class CasadiBlock(LeafBlock):
    """A block whose equations are CasADi expressions: an ODE or a static map.

    Ports
    -----
    one input per entry of ``inputs`` (``u`` for a single symbol), its width
    the symbol's length; one output per entry of ``outputs`` (``y`` for a single
    expression), its width the expression's number of elements (column-major).
    An output feeds an input through exactly when its expression contains that
    input's symbol (detected with ``casadi.symvar`` and ``casadi.depends_on``).

    Equations
    ---------
    with a state:  x' = f(t, x, u, p),  y = h(t, x, u, p),  x(0) = x0
    without:       y = h(t, u, p)

    Timing: continuous with a state or an explicit time symbol, inherited for a
    static map of the inputs.

    Parameters
    ----------
    name : str
        Block name.
    outputs : SX/MX expression or dict of str to expression
        The output equations ``h``.
    inputs : SX/MX symbol or dict of str to symbol, optional
        Input symbols (column vectors). A single symbol makes the port ``u``.
    state : SX/MX symbol, optional
        The state ``x`` (column vector); requires ``derivative``.
    derivative : SX/MX expression, optional
        ``f``, the same size as ``state``.
    x0 : float or array_like, optional
        Initial state (a scalar is broadcast). Default 0.
    parameters : dict of str to (symbol, default), optional
        Tunable parameters: each symbol (scalar, vector or matrix) becomes a
        declared parameter with the given default value.
    time : SX/MX scalar symbol, optional
        The symbol standing for time in the expressions.

    Raises
    ------
    SymbolicError
        A symbol is not purely symbolic or not a column, the derivative does
        not match the state, SX and MX are mixed, or an expression uses a symbol
        that is not declared (the message lists it).
    ParameterError
        ``x0`` or a parameter default has the wrong size.

    See Also
    --------
    CasadiBlock.from_function : the same from a ``casadi.Function``.

    Examples
    --------
    >>> import casadi as ca
    >>> x, u, k = ca.SX.sym("x"), ca.SX.sym("u"), ca.SX.sym("k")
    >>> lag = CasadiBlock("lag", {"y": x, "y_plus_u": x + u}, inputs=u, state=x,
    ...                   derivative=k * (u - x), parameters={"k": (k, 2.0)})
    >>> [port.depends_on for port in lag.outputs]
    [(), (0,)]
    """

    def __init__(
        self,
        name: str,
        outputs: Union[Symbolic, Mapping[str, Symbolic]],
        *,
        inputs: Optional[Union[Symbolic, Mapping[str, Symbolic]]] = None,
        state: Optional[Symbolic] = None,
        derivative: Optional[Symbolic] = None,
        x0: Optional[Any] = None,
        parameters: Optional[Mapping[str, tuple[Symbolic, Any]]] = None,
        time: Optional[Symbolic] = None,
    ) -> None:
        super().__init__(name)
        in_syms = _named(inputs, "u", name, "inputs")
        out_exprs = _named(outputs, "y", name, "outputs")
        if not out_exprs:
            raise SymbolicError("a CasADi block needs at least one output", block=name, parameter="outputs", found={})
        if (state is None) != (derivative is None):
            raise SymbolicError(
                "state and derivative go together", block=name, parameter="state, derivative",
                expected="both or neither", found=f"state={state!r}, derivative={derivative!r}",
            )
        params = self._parameter_symbols(parameters, name)
        symbols = {**{f"input {k!r}": v for k, v in in_syms.items()}, **{f"parameter {k!r}": s for k, (s, _) in params.items()}}
        if state is not None:
            symbols["state"] = state
        if time is not None:
            symbols["time"] = time
        kind = self._symbol_kind(symbols, {**out_exprs, **({"derivative": derivative} if derivative is not None else {})}, name)
        for what, sym in symbols.items():
            self._check_symbol(sym, what, kind, name, column=not what.startswith("parameter"))
        if time is not None and time.numel() != 1:
            raise SymbolicError("the time symbol must be a scalar", block=name, parameter="time", found=time.shape)
        out_exprs = {k: _expression(v, kind, f"outputs[{k!r}]", name) for k, v in out_exprs.items()}
        if derivative is not None and state is not None:  # they go together (checked above)
            derivative = _expression(derivative, kind, "derivative", name)
            if derivative.numel() != state.numel():
                raise SymbolicError(
                    "the derivative does not match the state", block=name, parameter="derivative",
                    expected=f"{state.numel()} elements", found=f"shape {derivative.shape}",
                )
        args = ([time] if time is not None else []) + ([state] if state is not None else [])
        args += list(in_syms.values()) + [s for s, _ in params.values()]
        results = ([derivative] if derivative is not None else []) + list(out_exprs.values())
        try:
            model = ca.Function(f"{name}_model", args, results)
        except RuntimeError as exc:
            free = _free_symbols(results, args)
            raise SymbolicError(
                "an expression uses a symbol that is not declared" if free else "the model could not be built",
                block=name, found=free or str(exc).splitlines()[-1][:200],
                hint="declare every symbol as an input, the state, the time or a parameter",
            ) from exc
        self.model = model
        self._declare(model, name, time is not None, state, x0, in_syms, params, out_exprs)

    # ------------------------------------------------------------ construction from a Function
    @classmethod
    def from_function(
        cls,
        name: str,
        function: ca.Function,
        *,
        x0: Optional[Any] = None,
        parameters: Optional[Union[Mapping[str, Any], Any]] = None,
    ) -> "CasadiBlock":
        """A CasADi block from a ``casadi.Function``.

        Parameters
        ----------
        name : str
            Block name.
        function : casadi.Function
            With *named* inputs: ``t`` is time, ``x`` the state, the names in
            ``parameters`` are parameters, every other input is an input port of
            that name. Outputs named ``xdot`` (or ``ode``) give the derivative,
            every other output is an output port of that name. With CasADi's
            default names (``i0, i1, ...`` / ``o0, o1, ...``) the inputs are
            positional ``(x, u, p)`` (``x`` only when ``x0`` is given, ``p`` only
            when ``parameters`` is) and the outputs ``(xdot, y)`` (``xdot`` only
            with a state; several outputs become ``y0, y1, ...``).
        x0 : float or array_like, optional
            Initial state; required for a positional state, default 0 for an
            input named ``x``.
        parameters : dict of str to default, or array_like, optional
            Default values of the parameter inputs (by name); for positional
            inputs a single default for ``p``.

        Returns
        -------
        CasadiBlock
        """
        if not isinstance(function, ca.Function):
            raise SymbolicError("expected a casadi.Function", block=name, found=type(function).__name__)
        in_names = list(function.name_in())
        out_names = list(function.name_out())
        sym = ca.SX.sym if function.is_a("SXFunction") else ca.MX.sym
        syms = [sym(n, function.size1_in(i), function.size2_in(i)) for i, n in enumerate(in_names)]
        try:
            exprs = function.call(syms)
        except RuntimeError as exc:  # pragma: no cover - a Function accepts its own symbols
            raise SymbolicError("the function could not be called on symbols", block=name, found=str(exc)[:200]) from exc
        positional = all(_DEFAULT_NAME.match(n) for n in in_names)
        if positional:
            roles = (["x"] if x0 is not None else []) + ["u"] + (["p"] if parameters is not None else [])
            if len(roles) != len(in_names):
                raise SymbolicError(
                    "the function's inputs do not match (x, u, p)", block=name,
                    expected=f"{len(roles)} inputs {tuple(roles)} (x with x0, p with parameters)",
                    found=f"{len(in_names)} inputs",
                    hint="name the function's inputs (t, x, parameter names, port names)",
                )
            in_names = roles
            if parameters is not None and not isinstance(parameters, Mapping):
                parameters = {"p": parameters}
        elif parameters is not None and not isinstance(parameters, Mapping):
            parameters = {"p": parameters}
        parameters = dict(parameters or {})
        missing = [k for k in parameters if k not in in_names]
        if missing:
            raise SymbolicError(
                "parameters name inputs the function does not have", block=name, parameter=", ".join(missing),
                expected=f"names among {in_names}",
            )
        by_name = dict(zip(in_names, syms))
        state = by_name.get("x")
        time = by_name.get("t")
        params = {k: (by_name[k], v) for k, v in parameters.items()}
        inputs = {n: s for n, s in by_name.items() if n not in ("x", "t") and n not in parameters}
        if all(_DEFAULT_NAME.match(n) for n in out_names):
            derivative = exprs[0] if state is not None else None
            rest = exprs[1:] if state is not None else exprs
            outputs = {"y": rest[0]} if len(rest) == 1 else {f"y{i}": e for i, e in enumerate(rest)}
        else:
            derivative = None
            outputs = {}
            for n, e in zip(out_names, exprs):
                if n in ("xdot", "ode"):
                    derivative = e
                else:
                    outputs[n] = e
        return cls(
            name, outputs, inputs=inputs or None, state=state, derivative=derivative,
            x0=x0, parameters=params or None, time=time,
        )

    # ------------------------------------------------------------ helpers
    def _declare(
        self,
        model: ca.Function,
        name: str,
        has_time: bool,
        state: Optional[Symbolic],
        x0: Any,
        in_syms: dict[str, Symbolic],
        params: dict[str, tuple[Symbolic, Any]],
        out_exprs: dict[str, Symbolic],
    ) -> None:
        n_in = len(in_syms)
        for port, s in in_syms.items():
            self.declare_input(port, int(s.numel()))
        for pname, (s, default) in params.items():
            self.declare_parameter(pname, _parameter_default(default, s, pname, name))
        pnames = list(params)
        offset = int(state is not None)

        def arguments(t: Any, x: Any, u: Any, p: Any) -> list[Any]:
            args = ([t] if has_time else []) + ([x.continuous] if state is not None else [])
            return args + list(u[:n_in]) + [p[k] for k in pnames]

        dependencies = self._dependencies(model, has_time, state is not None, list(in_syms), name)
        def output(index: int) -> Any:
            return lambda t, x, u, p: model.call(arguments(t, x, u, p))[index]

        for k, (port, expr) in enumerate(out_exprs.items()):
            self.declare_output(port, output(offset + k), width=int(expr.numel()), depends_on=dependencies[k])
        if state is not None:
            self.declare_continuous_state(
                initial_state(x0, int(state.numel()), name), lambda t, x, u, p: model.call(arguments(t, x, u, p))[0]
            )
        elif has_time:
            self.declare_sample_time(Continuous())
        else:
            self.declare_sample_time(Inherited())

    @staticmethod
    def _dependencies(
        model: ca.Function, has_time: bool, has_state: bool, ports: list[str], block: str
    ) -> list[tuple[str, ...]]:
        """The input ports each output's expression contains (on SX symbols)."""
        probe = [ca.SX.sym(f"blockrc_arg{i}", model.size1_in(i), model.size2_in(i)) for i in range(model.n_in())]
        try:
            outs = model.call(probe)
        except RuntimeError as exc:
            raise SymbolicError(
                "the model cannot be evaluated on SX symbols", block=block, found=str(exc).splitlines()[-1][:200],
                hint="blockrc fuses blocks into SX graphs; use operations that casadi can expand to SX",
            ) from exc
        first = int(has_time) + int(has_state)
        start = int(has_state)
        result = []
        for expr in outs[start:]:
            used = {s.name() for s in ca.symvar(expr)}
            deps = []
            for j, port in enumerate(ports):
                sym = probe[first + j]
                names = {s.name() for s in ca.symvar(sym)}
                if ca.depends_on(expr, sym) or used & names:
                    deps.append(port)
            result.append(tuple(deps))
        return result

    @staticmethod
    def _parameter_symbols(parameters: Any, block: str) -> dict[str, tuple[Symbolic, Any]]:
        if parameters is None:
            return {}
        if not isinstance(parameters, Mapping):
            raise SymbolicError(
                "parameters must be a dict of name to (symbol, default)", block=block, parameter="parameters",
                found=type(parameters).__name__,
            )
        out = {}
        for key, item in parameters.items():
            if not (isinstance(item, tuple) and len(item) == 2):
                raise SymbolicError(
                    "each parameter must be a (symbol, default) pair", block=block, parameter=str(key),
                    found=repr(item)[:80],
                )
            out[str(key)] = item
        return out

    @staticmethod
    def _symbol_kind(symbols: dict[str, Any], expressions: dict[str, Any], block: str) -> type:
        kinds = {type(v) for v in symbols.values()} | {
            type(v) for v in expressions.values() if isinstance(v, (ca.SX, ca.MX))
        }
        kinds = {k for k in kinds if k in (ca.SX, ca.MX)} or {ca.SX}
        if len(kinds) > 1:
            raise SymbolicError(
                "SX and MX are mixed", block=block, expected="all symbols and expressions SX, or all MX",
                found=sorted(k.__name__ for k in kinds),
            )
        return kinds.pop()

    @staticmethod
    def _check_symbol(sym: Any, what: str, kind: type, block: str, *, column: bool) -> None:
        if not isinstance(sym, (ca.SX, ca.MX)) or not sym.is_valid_input():
            raise SymbolicError(
                f"the {what} must be a pure CasADi symbol", block=block,
                expected=f"casadi.{kind.__name__}.sym(...)", found=repr(sym)[:80],
            )
        if column and sym.shape[1] != 1:
            raise SymbolicError(
                f"the {what} must be a column vector", block=block, expected="shape (n, 1)", found=f"shape {sym.shape}"
            )


def _named(value: Any, default: str, block: str, what: str) -> dict[str, Any]:
    """A dict of name to symbol/expression from a single one or a mapping."""
    if value is None:
        return {}
    if isinstance(value, Mapping):
        return {str(k): v for k, v in value.items()}
    if isinstance(value, (ca.SX, ca.MX, ca.DM, int, float, np.ndarray)):
        return {default: value}
    raise SymbolicError(
        f"{what} must be a CasADi symbol/expression or a dict of them", block=block, parameter=what,
        found=type(value).__name__,
    )


def _free_symbols(expressions: list[Any], declared: list[Any]) -> list[str]:
    """Names of the symbols in ``expressions`` that are not among ``declared``."""
    known = {s.name() for d in declared for s in ca.symvar(d)}
    free = []
    for e in expressions:
        for s in ca.symvar(e):
            if s.name() not in known and s.name() not in free:
                free.append(s.name())
    return free


def _parameter_default(default: Any, sym: Any, parameter: str, block: str) -> np.ndarray:
    """The default value of a parameter, shaped like its symbol (vector for a column)."""
    try:
        value = np.array(default, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ParameterError("parameter default must be numeric", block=block, parameter=parameter, found=repr(default)) from exc
    rows, cols = sym.shape
    if cols == 1 and value.size == rows and (value.ndim <= 1 or value.shape == (rows, 1)):
        return value.reshape(-1) if rows > 1 else value.reshape(())
    if cols > 1 and value.shape == (rows, cols):
        return value
    raise ParameterError(
        "parameter default does not match its symbol", block=block, parameter=parameter,
        expected=f"shape {(rows, cols)}" if cols > 1 else f"{rows} values", found=f"shape {value.shape}",
    )


def _expression(value: Any, kind: Any, what: str, block: str) -> Any:
    """``value`` as a CasADi expression of ``kind`` (SX or MX), or a SymbolicError naming it."""
    if isinstance(value, kind):
        return value
    try:
        return kind(value)
    except (NotImplementedError, RuntimeError, TypeError, ValueError, OverflowError) as exc:
        raise SymbolicError(
            f"{what} is not a CasADi expression", block=block, parameter=what.split("[")[0],
            expected=f"a casadi.{kind.__name__} expression or a number", found=repr(value)[:80],
        ) from exc
