"""PythonFunction: a plain Python callable as a block."""

import casadi as ca
import numpy as np
import pytest
from scipy.signal import cont2discrete, dlsim

from blockrc import (
    CasadiBlock, Clock, Constant, DiagramBuilder, DiscreteTransferFunction, Integrator, PythonFunction, Saturation,
    Sine, StateSpace, Step, Sum, TransferFunction, TransportDelay, simulate,
)
from blockrc.errors import (
    AlgebraicLoopError, BlockDefinitionError, DiagramError, NonFiniteValueError, ParameterError, SampleTimeError, SimulationError,
)

from .conftest import TIGHT, at_hits, hit_times, run_both_paths


def squared_sine(block):
    """Sine(2t) -> block -> integrator."""
    b = DiagramBuilder("top")
    s = b.add(Sine("s", omega=2.0))
    b.add(block)
    i = b.add(Integrator("i"))
    b.connect(s.output("y"), block.input("u"))
    b.connect(block.output("y"), i.input("u"))
    return b.build()


def test_continuous_python_function_runs_interpreted_and_matches_the_closed_form():
    f = PythonFunction("f", lambda t, u, k: k * u**2, parameters={"k": 3.0})
    d = squared_sine(f)
    r = simulate(d, 2.0, **TIGHT)
    assert r.engine == "interpreted"
    # integral of 3 sin^2(2s) over [0, t] = 3 (t/2 - sin(4t)/8)
    assert np.max(np.abs(r["i.y"].ravel() - 3.0 * (r.time / 2 - np.sin(4 * r.time) / 8))) < 1e-10
    # the same map written symbolically, on the compiled path, agrees to 1e-9
    u, k = ca.SX.sym("u"), ca.SX.sym("k")
    symbolic = squared_sine(CasadiBlock("f", k * u**2, inputs=u, parameters={"k": (k, 3.0)}))
    rc = simulate(symbolic, 2.0, engine="compiled", **TIGHT)
    assert np.array_equal(rc.time, r.time)
    assert np.max(np.abs(rc["i.y"] - r["i.y"])) < 1e-9 and np.max(np.abs(rc["f.y"] - r["f.y"])) < 1e-9


def test_parameters_are_tunable_per_context():
    f = PythonFunction("f", lambda t, u, K, b: K @ u + b, inputs=2, outputs=2,
                       parameters={"K": [[1.0, 2.0], [0.0, -1.0]], "b": [0.5, 0.0]})
    b = DiagramBuilder("top")
    c = b.add(Constant("c", [1.0, 3.0]))
    b.add(f)
    b.connect(c.output("y"), f.input("u"))
    d = b.build()
    assert simulate(d, 0.1)["f.y"][-1].tolist() == [7.5, -3.0]
    ctx = d.create_context()
    ctx.set_parameter("f", "K", np.eye(2))
    ctx.set_parameter("f", "b", [0.0, 1.0])
    assert simulate(d, 0.1, context=ctx)["f.y"][-1].tolist() == [1.0, 4.0]


def test_source_without_inputs_and_several_outputs():
    f = PythonFunction("src", lambda t: (np.cos(t), [t, 2 * t]), inputs=0, outputs={"c": 1, "line": 2}, feedthrough=False)
    assert f.input_names == () and f.output_names == ("c", "line")
    b = DiagramBuilder("top")
    b.add(f)
    r = simulate(b.build(), 1.0)
    assert np.max(np.abs(r["src.c"].ravel() - np.cos(r.time))) < 1e-15
    assert np.array_equal(r["src.line"], np.column_stack([r.time, 2 * r.time]))


def test_multiple_inputs_outputs_as_a_dict_and_partial_feedthrough():
    # y = integral of (u0 - u1); the 'phase' output depends only on t, so a loop through it is fine
    def f(t, u0, u1):
        return {"diff": u0 - u1, "phase": np.sin(t)}

    block = PythonFunction("f", f, inputs=[1, 1], outputs={"diff": 1, "phase": 1}, feedthrough={"diff": ["u0", "u1"]})
    assert [p.depends_on for p in block.outputs] == [(0, 1), ()]
    b = DiagramBuilder("top")
    b.add(block)
    one = b.add(Constant("one", 1.0))
    i = b.add(Integrator("i"))
    b.connect(one.output("y"), block.input("u0"))
    b.connect(block.output("phase"), block.input("u1"))  # a loop through the non-feedthrough output
    b.connect(block.output("diff"), i.input("u"))
    r = simulate(b.build(), 2.0, **TIGHT)
    assert np.max(np.abs(r["i.y"].ravel() - (r.time - (1 - np.cos(r.time))))) < 1e-10


def test_a_loop_through_a_feedthrough_output_is_an_algebraic_loop():
    block = PythonFunction("f", lambda t, u: 0.5 * u)
    b = DiagramBuilder("top")
    b.add(block)
    s = b.add(Sum("s", "++"))
    c = b.add(Constant("c", 1.0))
    b.connect(c.output("y"), s.input("u0"))
    b.connect(block.output("y"), s.input("u1"))
    b.connect(s.output("y"), block.input("u"))
    with pytest.raises(AlgebraicLoopError, match=r"(?s)algebraic loop.*top/f.y -> top/s.u1"):
        b.build()


def test_an_input_declared_without_feedthrough_reaches_the_function_as_nan():
    block = PythonFunction("f", lambda t, u: 2 * u, feedthrough=False)
    b = DiagramBuilder("top")
    c = b.add(Constant("c", 1.0))
    b.add(block)
    b.connect(c.output("y"), block.input("u"))
    with pytest.raises(NonFiniteValueError, match=r"(?s)not finite.*block: top/f.*port: y"):
        simulate(b.build(), 0.1)


def test_periodic_python_function_is_a_nonlinear_sampler_on_both_paths():
    # sin -> saturating sampler (Python, periodic) -> continuous lag: exact ZOH discretisation at the hits
    calls = []

    def saturate(t, u, limit):
        calls.append(t)
        return np.clip(u, -limit, limit)

    T, n = 0.1, 31
    sampler = PythonFunction("sat", saturate, parameters={"limit": 0.5}, period_s=T)
    assert str(sampler.sample_time) == "periodic(1/10)"
    b = DiagramBuilder("top")
    s = b.add(Sine("s", omega=2.0))
    b.add(sampler)
    plant = b.add(StateSpace("plant", [[-3.0]], [[3.0]], [[1.0]]))
    b.connect(s.output("y"), sampler.input("u"))
    b.connect(sampler.output("y"), plant.input("u"))
    d = b.build()
    r = run_both_paths(d, (n - 1) * T)
    tk = hit_times(T, n)
    u = np.clip(np.sin(2.0 * tk), -0.5, 0.5)
    assert np.array_equal(at_hits(r, "sat.y", T, n).ravel(), u)
    Ad, Bd, Cd, Dd, _ = cont2discrete((np.array([[-3.0]]), np.array([[3.0]]), np.array([[1.0]]), np.array([[0.0]])), T, method="zoh")
    _, y_ref, _ = dlsim((Ad, Bd, Cd, Dd, T), u, t=tk)
    assert np.max(np.abs(at_hits(r, "plant.y", T, n) - y_ref)) < 1e-10
    # Python ran only at the hits (and once before the first, S4), on both paths
    calls.clear()
    simulate(d, (n - 1) * T, engine="compiled")
    assert n <= len(calls) <= n + 1 and set(np.round(calls, 12)) <= set(np.round(tk, 12))


def test_periodic_output_before_the_first_hit_uses_zero_inputs():
    block = PythonFunction("f", lambda t, u: u + 10.0, period_s=1.0, offset_s=0.5)
    b = DiagramBuilder("top")
    c = b.add(Constant("c", 1.0))
    b.add(block)
    b.connect(c.output("y"), block.input("u"))
    r = run_both_paths(b.build(), 1.0)
    assert r.sample("f.y", [0.25, 0.75]).ravel().tolist() == [10.0, 11.0]


def test_function_gets_copies_of_its_inputs():
    def mutate(t, u):
        u[:] = -99.0  # must not reach the signal vector
        return u.sum()

    b = DiagramBuilder("top")
    clock = b.add(Clock("clock"))
    f = b.add(PythonFunction("f", mutate))
    i = b.add(Integrator("i"))
    b.connect(clock.output("y"), f.input("u"))
    b.connect(clock.output("y"), i.input("u"))
    r = simulate(b.build(), 1.0, **TIGHT)
    assert np.array_equal(r["clock.y"].ravel(), r.time)
    assert abs(r["i.y"][-1, 0] - 0.5) < 1e-12


def test_the_compiled_path_refuses_a_continuous_python_function():
    with pytest.raises(SimulationError, match=r"(?s)compiled path needs every continuous block to be symbolic.*top/f"):
        simulate(squared_sine(PythonFunction("f", lambda t, u: u)), 1.0, engine="compiled")


# ---------------------------------------------------------------- errors during the run
def one_block(block, value=1.0):
    b = DiagramBuilder("top")
    c = b.add(Constant("c", value))
    b.add(block)
    b.connect(c.output("y"), block.input(block.input_names[0]))
    return b.build()


@pytest.mark.parametrize(
    "function, outputs, message",
    [
        (lambda t, u: [u[0], u[0]], 1, r"(?s)wrong shape.*block: top/f.*port: y.*time: 0.0.*expected: a scalar.*found: shape \(2,\)"),
        (lambda t, u: 1.0, 2, r"(?s)wrong shape.*port: y.*expected: an array of 2 elements.*found: shape \(\)"),
        (lambda t, u: np.ones((2, 2)), 4, r"(?s)wrong shape.*expected: an array of 4 elements.*found: shape \(2, 2\)"),
        (lambda t, u: "big", 1, r"(?s)non-numeric value.*port: y.*found: 'big'"),
        (lambda t, u: (u, u, u), [1, 1], r"(?s)one value per output port.*port: y0.*expected: a tuple/list of 2 values.*found: tuple of length 3"),
        (lambda t, u: {"y0": u}, {"y0": 1, "y1": 1}, r"(?s)lacks output ports.*port: y1.*found: keys \['y0'\]"),
    ],
)
def test_a_wrong_result_names_block_port_time_expected_and_found(function, outputs, message):
    d = one_block(PythonFunction("f", function, outputs=outputs))
    with pytest.raises(BlockDefinitionError, match=message):
        simulate(d, 0.1)


def test_an_exception_in_the_function_names_block_path_port_and_time():
    def fails(t, u):
        if t > 0.5:
            raise ZeroDivisionError("no")
        return u

    with pytest.raises(BlockDefinitionError, match=r"(?s)output 'y' raised an exception.*block: top/f.*time: 0.5.*ZeroDivisionError: no") as info:
        simulate(one_block(PythonFunction("f", fails)), 1.0)
    assert isinstance(info.value.__cause__, ZeroDivisionError)


def test_nan_from_the_function_names_block_and_time():
    with pytest.raises(NonFiniteValueError, match=r"(?s)not finite.*block: top/f.*port: y.*time"):
        simulate(one_block(PythonFunction("f", lambda t, u: np.log(u - 2.0))), 0.1)


def test_a_wrong_result_in_a_subsystem_names_the_full_path():
    inner = DiagramBuilder("sub")
    f = inner.add(PythonFunction("f", lambda t, u: [u[0], u[0]]))
    inner.export_input(f.input("u"), "u")
    inner.export_output(f.output("y"), "y")
    b = DiagramBuilder("top")
    c = b.add(Constant("c", 1.0))
    sub = b.add(inner.build())
    b.connect(c.output("y"), sub.input("u"))
    with pytest.raises(BlockDefinitionError, match=r"block: top/sub/f"):
        simulate(b.build(), 0.1)


# ---------------------------------------------------------------- errors at construction
@pytest.mark.parametrize(
    "function, kwargs, error, message",
    [
        (3.0, {}, ParameterError, r"(?s)function must be callable.*block: f.*found: 3.0"),
        (lambda t: t, {}, ParameterError, r"(?s)does not accept the block's arguments.*expected: f\(t, input0\)"),
        (lambda t, u: u, dict(parameters={"k": 1.0}), ParameterError, r"(?s)does not accept.*expected: f\(t, input0, k=...\)"),
        (lambda t, u: u, dict(inputs=0), ParameterError, r"(?s)does not accept.*expected: f\(t\)"),
        (lambda t, u: u, dict(inputs=-1), ParameterError, r"(?s)inputs is too small.*expected: int >= 1"),
        (lambda t, u: u, dict(outputs=0), ParameterError, r"(?s)outputs is too small"),
        (lambda t, u: u, dict(outputs={}), ParameterError, r"(?s)outputs must not be empty"),
        (lambda t, u: u, dict(outputs="y"), ParameterError, r"(?s)outputs must be a width, a list of widths or a dict"),
        (lambda t, u: u, dict(inputs={"u": 1.5}), ParameterError, r"(?s)inputs\['u'\] must be an integer.*found: 1.5"),
        (lambda t, u: u, dict(feedthrough={"z": ["u"]}), ParameterError, r"(?s)unknown output port.*expected: outputs among \['y'\].*found: \['z'\]"),
        (lambda t, u: u, dict(feedthrough={"y": ["v"]}), ParameterError, r"(?s)unknown input port.*parameter: feedthrough\['y'\].*found: \['v'\]"),
        (lambda t, u: u, dict(feedthrough="yes"), ParameterError, r"(?s)feedthrough must be True, False or a dict"),
        (lambda t, u, k: u, dict(parameters={"k": "high"}), ParameterError, r"(?s)k must be numeric.*block: f"),
        (lambda t, u, k: u, dict(parameters={"k": np.ones((2, 2, 2))}), ParameterError, r"(?s)scalar, vector or matrix.*parameter: k"),
        (lambda t, u: u, dict(parameters=[1.0]), ParameterError, r"(?s)parameters must be a dict.*found: list"),
        (lambda t, u: u, dict(period_s=0.0), SampleTimeError, r"(?s)sample period must be positive"),
        (lambda t, u: u, dict(period_s=0.1, offset_s=0.2), SampleTimeError, r"(?s)offset must lie in \[0, period\)"),
        (lambda t, u: u, dict(offset_s=0.2), ParameterError, r"(?s)offset_s needs period_s.*found: 0.2"),
    ],
)
def test_python_function_rejects_bad_arguments(function, kwargs, error, message):
    with pytest.raises(error, match=message):
        PythonFunction("f", function, **kwargs)


def test_python_function_rejects_bad_names():
    with pytest.raises(DiagramError, match=r"(?s)invalid parameter name.*found: '1k'"):
        PythonFunction("f", lambda t, u, **p: u, parameters={"1k": 1.0})
    with pytest.raises(DiagramError, match=r"(?s)invalid port name.*found: 'a b'"):
        PythonFunction("f", lambda t, u: u, inputs={"a b": 1})
    with pytest.raises(DiagramError, match=r"(?s)invalid block name"):
        PythonFunction("f/g", lambda t, u: u)


def test_builtins_without_a_signature_are_accepted():
    block = PythonFunction("f", max, inputs=[1, 1])  # inspect.signature(max) fails: checked at the first call
    b = DiagramBuilder("top")
    c2, c3 = b.add(Constant("c2", 2.0)), b.add(Constant("c3", 3.0))
    b.add(block)
    b.connect(c2.output("y"), block.input("u0"))
    b.connect(c3.output("y"), block.input("u1"))
    r = simulate(b.build(), 1.0)
    assert np.array_equal(r["f.y"].ravel(), np.maximum(r.time, 3.0))  # max(t, 2, 3)


def test_outputs_of_one_evaluation_share_one_call():
    times = []

    def f(t, u):
        times.append(t)
        return u, 2 * u, 3 * u

    b = DiagramBuilder("top")
    s = b.add(Sine("s", omega=2.0))
    block = b.add(PythonFunction("f", f, outputs=[1, 1, 1]))
    b.connect(s.output("y"), block.input("u"))
    r = simulate(b.build(), 1.0)
    assert np.max(np.abs(r["f.y2"] - 3 * r["s.y"])) < 1e-15
    assert len(times) == len(set(times)) <= len(r.time)  # not three calls per sample


def test_periodic_python_sensor_in_a_multirate_delayed_loop_agrees_on_both_paths():
    # plant 1/(s+1) -> distorting sensor (Python, 0.05 s, offset 0.025) -> PI (discrete TF, 0.1 s)
    # -> saturation -> transport delay 0.15 s -> plant; reference step at 0.2 s
    b = DiagramBuilder("loop")
    ref = b.add(Step("ref", 0.2))
    plant = b.add(TransferFunction("plant", [1.0], [1.0, 1.0]))
    sensor = b.add(PythonFunction("sensor", lambda t, y, c: y + c * y**3, parameters={"c": 0.1},
                                  period_s=0.05, offset_s=0.025))
    err = b.add(Sum("err", "+-"))
    pi = b.add(DiscreteTransferFunction("pi", [2.0, -1.5], [1.0, -1.0], period_s=0.1))
    sat = b.add(Saturation("sat", -3.0, 3.0))
    dead = b.add(TransportDelay("dead", 0.15))
    b.connect(plant.output("y"), sensor.input("u"))
    b.connect(ref.output("y"), err.input("u0"))
    b.connect(sensor.output("y"), err.input("u1"))
    b.connect(err.output("y"), pi.input("u"))
    b.connect(pi.output("y"), sat.input("u"))
    b.connect(sat.output("y"), dead.input("u"))
    b.connect(dead.output("y"), plant.input("u"))
    r = run_both_paths(b.build(), 1.5)
    tk = hit_times(0.05, 30, 0.025)
    y = r.sample("plant.y", tk).ravel()  # continuous at the hits: the sensor saw exactly these values
    assert np.max(np.abs(at_hits(r, "sensor.y", 0.05, 30, 0.025).ravel() - (y + 0.1 * y**3))) < 1e-12
    assert r.sample("dead.y", 0.3)[0, 0] == 0.0 and r.sample("dead.y", 0.36)[0, 0] != 0.0  # PI acts at 0.2, seen 0.15 s later
