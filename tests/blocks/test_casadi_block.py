"""CasADi block: ODEs and static maps from expressions or a casadi.Function."""

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from blockrc import CasadiBlock, Constant, DiagramBuilder, Sine, Step
from blockrc.errors import ParameterError, SymbolicError

from .conftest import run_both_paths


def lag_block(k=2.0):
    x, u, kk = ca.SX.sym("x"), ca.SX.sym("u"), ca.SX.sym("k")
    return CasadiBlock("lag", {"y": x, "y_plus_u": x + u}, inputs=u, state=x, derivative=kk * (u - x), parameters={"k": (kk, k)})


def driven(block, source):
    b = DiagramBuilder("top")
    s = b.add(source)
    b.add(block)
    b.connect(s.output("y"), block.input(block.input_names[0]))
    return b.build()


def test_first_order_ode_step_response_and_feedthrough_detection():
    block = lag_block()
    assert [p.depends_on for p in block.outputs] == [(), (0,)]
    d = driven(block, Step("s", 0.0))
    r = run_both_paths(d, 2.0)
    assert np.max(np.abs(r["lag.y"].ravel() - (1.0 - np.exp(-2.0 * r.time)))) < 1e-10
    assert np.max(np.abs(r["lag.y_plus_u"].ravel() - (2.0 - np.exp(-2.0 * r.time)))) < 1e-10
    ctx = d.create_context()
    ctx.set_parameter("lag", "k", 5.0)
    assert abs(run_both_paths(d, 1.0, context=ctx)["lag.y"][-1, 0] - (1.0 - np.exp(-5.0))) < 1e-10


def test_nonlinear_pendulum_matches_scipy():
    x, u = ca.SX.sym("x", 2), ca.SX.sym("u")
    g, c = ca.SX.sym("g"), ca.SX.sym("c")
    rhs = ca.vertcat(x[1], -g * ca.sin(x[0]) - c * x[1] + u)
    block = CasadiBlock("pend", x[0], inputs=u, state=x, derivative=rhs, x0=[1.0, 0.0], parameters={"g": (g, 9.81), "c": (c, 0.3)})
    r = run_both_paths(driven(block, Sine("torque", 0.5, omega=1.7)), 3.0)
    ref = solve_ivp(
        lambda t, z: [z[1], -9.81 * np.sin(z[0]) - 0.3 * z[1] + 0.5 * np.sin(1.7 * t)],
        (0.0, 3.0), [1.0, 0.0], method="DOP853", rtol=1e-13, atol=1e-14, dense_output=True,
    )
    assert np.max(np.abs(r["pend.y"].ravel() - ref.sol(r.time)[0])) < 1e-8


def test_static_map_with_time_is_continuous():
    t, u = ca.SX.sym("t"), ca.SX.sym("u", 2)
    block = CasadiBlock("m", ca.vertcat(ca.sin(t) * u[0], u[0] * u[1]), inputs=u, time=t)
    assert str(block.sample_time) == "continuous" and block.outputs[0].width == 2
    r = run_both_paths(driven(block, Constant("c", [2.0, 3.0])), 1.0)
    assert np.max(np.abs(r["m.y"] - np.column_stack([2.0 * np.sin(r.time), np.full(r.time.size, 6.0)]))) < 1e-15
    u1 = ca.SX.sym("u")
    assert str(CasadiBlock("sq", u1**2, inputs=u1).sample_time) == "inherited"


def test_from_a_positional_function():
    x, u, p = ca.SX.sym("x"), ca.SX.sym("u"), ca.SX.sym("p")
    f = ca.Function("f", [x, u, p], [p * (u - x), 3.0 * x])
    block = CasadiBlock.from_function("lag", f, x0=0.5, parameters=2.0)
    assert block.input_names == ("u",) and block.output_names == ("y",)
    r = run_both_paths(driven(block, Step("s", 0.0)), 1.0)
    assert np.max(np.abs(r["lag.y"].ravel() - 3.0 * (1.0 - 0.5 * np.exp(-2.0 * r.time)))) < 1e-9


def test_from_a_named_function():
    x, force, m = ca.SX.sym("x", 2), ca.SX.sym("force"), ca.SX.sym("mass")
    f = ca.Function("cart", [x, force, m], [ca.vertcat(x[1], force / m), x[0]], ["x", "force", "mass"], ["xdot", "position"])
    block = CasadiBlock.from_function("cart", f, parameters={"mass": 2.0})
    assert block.input_names == ("force",) and block.output_names == ("position",)
    r = run_both_paths(driven(block, Constant("f", 1.0)), 2.0)
    assert np.max(np.abs(r["cart.position"].ravel() - r.time**2 / 4.0)) < 1e-10


def test_mx_expressions_are_accepted():
    x, u = ca.MX.sym("x"), ca.MX.sym("u")
    block = CasadiBlock("lag", x, inputs=u, state=x, derivative=u - x)
    r = run_both_paths(driven(block, Step("s", 0.0)), 1.0)
    assert np.max(np.abs(r["lag.y"].ravel() - (1.0 - np.exp(-r.time)))) < 1e-10


def test_casadi_block_errors():
    x, u, z = ca.SX.sym("x"), ca.SX.sym("u"), ca.SX.sym("z")
    with pytest.raises(SymbolicError, match=r"(?s)state and derivative go together.*block: b"):
        CasadiBlock("b", x, inputs=u, state=x)
    with pytest.raises(SymbolicError, match=r"(?s)a symbol that is not declared.*block: b.*z"):
        CasadiBlock("b", u + z, inputs=u)
    with pytest.raises(SymbolicError, match=r"(?s)the derivative does not match the state.*expected: 1 elements"):
        CasadiBlock("b", x, inputs=u, state=x, derivative=ca.vertcat(u, u))
    with pytest.raises(SymbolicError, match=r"(?s)must be a pure CasADi symbol"):
        CasadiBlock("b", 2 * u, inputs=2 * u)
    with pytest.raises(SymbolicError, match=r"(?s)SX and MX are mixed"):
        CasadiBlock("b", ca.MX.sym("v"), inputs=u)
    with pytest.raises(SymbolicError, match=r"(?s)needs at least one output"):
        CasadiBlock("b", {}, inputs=u)
    with pytest.raises(SymbolicError, match=r"(?s)expected a casadi.Function.*found: str"):
        CasadiBlock.from_function("b", "f")
    f = ca.Function("f", [x, u], [u - x])
    with pytest.raises(SymbolicError, match=r"(?s)the function's inputs do not match \(x, u, p\).*expected: 1 inputs"):
        CasadiBlock.from_function("b", f)
    k = ca.SX.sym("k", 2)
    with pytest.raises(ParameterError, match=r"(?s)parameter default does not match its symbol.*parameter: k.*expected: 2 values"):
        CasadiBlock("b", ca.dot(k, k) * u, inputs=u, parameters={"k": (k, [1.0, 2.0, 3.0])})
    with pytest.raises(ParameterError, match=r"(?s)x0 has the wrong size"):
        CasadiBlock("b", x, inputs=u, state=x, derivative=u - x, x0=[1.0, 2.0])
