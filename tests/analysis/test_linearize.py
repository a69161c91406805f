"""Linearisation of diagrams into python-control systems, against known systems."""

import control
import numpy as np
import pytest

from blockrc import DiagramBuilder, Integrator
from blockrc.analysis import LoopFunction, linearize
from blockrc.analysis import spline_plant
from blockrc.blocks import FIR, DiscreteTransferFunction, Gain, MovingAverage, Sum, UnitDelay, ZeroOrderHold
from blockrc.errors import DiagramError, ParameterError
from blockrc.robots import ArmParameters, forward_dynamics
from blockrc.robots.blocks import TwoLinkArm


def mass_spring_damper(c: float = 0.5, k: float = 4.0):
    b = DiagramBuilder("msd")
    s = b.add(Sum("acc", "+--", width=1))
    v, x = b.add(Integrator("v")), b.add(Integrator("x"))
    kc, kk = b.add(Gain("c", c)), b.add(Gain("k", k))
    b.connect(s.output("y"), v.input("u"))
    b.connect(v.output("y"), x.input("u"))
    b.connect(v.output("y"), kc.input("u"))
    b.connect(x.output("y"), kk.input("u"))
    b.connect(kc.output("y"), s.input("u1"))
    b.connect(kk.output("y"), s.input("u2"))
    b.export_input(s.input("u0"), "F")
    b.export_output(x.output("y"), "x")
    return b.build()


def test_continuous_mass_spring_damper_has_the_known_transfer_function():
    sys = linearize(mass_spring_damper())
    assert sys.dt == 0 and sys.input_labels == ["F"] and sys.output_labels == ["x"]
    tf = control.ss2tf(sys)
    assert np.allclose(np.ravel(tf.num[0][0])[-1:], [1.0]) and np.allclose(np.ravel(tf.den[0][0]), [1, 0.5, 4])
    w = np.logspace(-1, 1, 20)
    expected = 1 / ((1j * w) ** 2 + 0.5j * w + 4)
    assert np.max(np.abs(np.ravel(control.frequency_response(sys, w).complex) - expected)) < 1e-12


def test_nonlinear_arm_at_the_hanging_equilibrium_matches_finite_differences():
    params = ArmParameters.from_case()
    b = DiagramBuilder("arm_only")
    arm = b.add(TwoLinkArm("arm", params, q0=(-np.pi / 2, 0.0)))
    b.export_input(arm.input("tau"), "tau")
    b.export_output(arm.output("q"), "q")
    diagram = b.build()
    sys = linearize(diagram)

    def f(x, tau):
        return np.concatenate([x[2:], np.asarray(forward_dynamics(x[:2], x[2:], tau, params)).ravel()])

    x0, u0, eps = np.array([-np.pi / 2, 0, 0, 0]), np.zeros(2), 1e-6
    a = np.column_stack([(f(x0 + eps * e, u0) - f(x0 - eps * e, u0)) / (2 * eps) for e in np.eye(4)])
    bm = np.column_stack([(f(x0, u0 + eps * e) - f(x0, u0 - eps * e)) / (2 * eps) for e in np.eye(2)])
    assert np.allclose(sys.A, a, atol=1e-7) and np.allclose(sys.B, bm, atol=1e-7)
    assert np.allclose(sys.C, np.hstack([np.eye(2), np.zeros((2, 2))]))
    assert np.all(np.real(control.poles(sys)) < 1e-9)  # friction: stable or marginal hanging arm


def test_operating_point_from_a_context():
    diagram = mass_spring_damper()
    ctx = diagram.create_context()
    ctx.set_continuous_state("msd/x", [1.0])
    assert np.allclose(linearize(diagram, context=ctx).A, [[-0.5, -4.0], [1.0, 0.0]])  # linear: same A
    with pytest.raises(ParameterError, match="no such exported input"):
        linearize(diagram, inputs={"G": 1.0})


def test_discrete_transfer_function_round_trips():
    tf = control.tf([0.2, 0.1], [1, -0.7, 0.1], 0.1)
    b = DiagramBuilder("dtf")
    blk = b.add(DiscreteTransferFunction("g", tf))
    b.export_input(blk.input("u"), "u")
    b.export_output(blk.output("y"), "y")
    sys = linearize(b.build())
    assert sys.dt == pytest.approx(0.1)
    w = np.linspace(0.1, np.pi / 0.1, 50)
    assert np.max(np.abs(control.frequency_response(sys, w).complex - control.frequency_response(tf, w).complex)) < 1e-12


def test_fig3_loop_from_blocks_has_the_loop_function_response():
    loop = LoopFunction.truncated(3, 4, 1.3, 0.5)
    b = DiagramBuilder("fig3_open_loop")
    fir = b.add(FIR("fir", loop.taps, 0.5))
    kp = b.add(Gain("kp", 1.3))
    plant = b.add(DiscreteTransferFunction("plant", spline_plant.transfer_function(3, 0.5)))
    b.connect(fir.output("y"), kp.input("u"))
    b.connect(kp.output("y"), plant.input("u"))
    b.export_input(fir.input("u"), "u")
    b.export_output(plant.output("y"), "y")
    sys = linearize(b.build())
    w = np.linspace(0, np.pi / 0.5, 101)
    response = np.ravel(control.frequency_response(sys, w).complex) * np.exp(1j * w * 0.5 * (loop.lag + loop.r))
    assert np.max(np.abs(response - loop.evaluate(w))) < 1e-12


def test_multirate_discrete_diagram_is_lifted_over_the_hyperperiod():
    b = DiagramBuilder("two_rates")
    fast = b.add(UnitDelay("fast", 0.1))
    slow = b.add(UnitDelay("slow", 0.2))
    b.connect(fast.output("y"), slow.input("u"))
    b.export_input(fast.input("u"), "u")
    b.export_output(slow.output("y"), "y")
    sys = linearize(b.build())
    assert sys.dt == pytest.approx(0.2)
    assert sys.output_labels == ["y@0", "y@1"]
    # over one hyperperiod: fast <- u (twice), slow <- fast (at t = 0): x+ = [u, x_fast]
    assert np.allclose(sys.A, [[0, 0], [1, 0]]) and np.allclose(sys.B, [[1], [0]])
    assert np.allclose(sys.C, [[0, 1], [0, 1]]) and np.allclose(sys.D, 0)


def test_hybrid_and_delayed_diagrams_are_refused_with_the_reason():
    b = DiagramBuilder("hybrid")
    x = b.add(Integrator("x"))
    zoh = b.add(ZeroOrderHold("zoh", 0.1))
    b.connect(zoh.output("y"), x.input("u"))
    b.export_input(zoh.input("u"), "u")
    b.export_output(x.output("y"), "y")
    with pytest.raises(DiagramError, match="hybrid"):
        linearize(b.build())
    b = DiagramBuilder("delayed")
    ma = b.add(MovingAverage("ma", 0.5))
    b.export_input(ma.input("u"), "u")
    b.export_output(ma.output("y"), "y")
    with pytest.raises(DiagramError, match="delayed inputs") as info:
        linearize(b.build())
    assert "delayed/ma" in str(info.value)


def test_discrete_closed_loop_model_matches_python_control_feedback():
    import importlib.util
    from pathlib import Path

    spec = importlib.util.spec_from_file_location("discrete_pi", Path(__file__).parent / "data" / "discrete_pi.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    sys = linearize(module.build(kp=0.5, ki=2.0))
    T = module.PERIOD_S
    pi = control.ss(1.0, T, 2.0, 0.5 + 2.0 * T, T)
    plant = control.c2d(control.tf([1.0], [0.5, 1.0]), T)
    expected = control.feedback(pi * plant, 1)
    w = np.linspace(0.01, np.pi / T, 80)
    got = np.ravel(control.frequency_response(sys, w).complex)
    want = np.ravel(control.frequency_response(expected, w).complex)
    assert np.max(np.abs(got - want)) < 1e-12
