"""Linearisation of diagrams into python-control systems, against known systems."""

import importlib.util
from pathlib import Path

import control
import numpy as np
import pytest

from blockrc import DiagramBuilder, Integrator
from blockrc.analysis import LoopFunction, linearize
from blockrc.analysis import spline_plant
from blockrc.analysis.loop_opening import open_loop_at
from blockrc.blocks import (
    FIR,
    DiscreteStateSpace,
    DiscreteTransferFunction,
    Gain,
    MovingAverage,
    StateSpace,
    Sum,
    TransferFunction,
    TransportDelay,
    UnitDelay,
    ZeroOrderHold,
)
from blockrc.errors import DiagramError, ParameterError
from blockrc.robots import ArmParameters, forward_dynamics
from blockrc.robots.blocks import TwoLinkArm

MODELS = Path(__file__).resolve().parents[2] / "models"


def load_model(name: str):
    spec = importlib.util.spec_from_file_location(name, MODELS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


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
    params = ArmParameters.table1()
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


def plant_behind_a_hold(period_s: float):
    """u -> ZOH -> a continuous second-order plant (StateSpace with feedthrough) -> y."""
    a = [[0.0, 1.0], [-4.0, -0.6]]
    b_, c, d = [[0.0], [2.0]], [[1.0, 0.3]], [[0.1]]
    b = DiagramBuilder("held_plant")
    zoh = b.add(ZeroOrderHold("zoh", period_s, width=1))
    plant = b.add(StateSpace("plant", a, b_, c, d))
    b.connect(zoh.output("y"), plant.input("u"))
    b.export_input(zoh.input("u"), "u")
    b.export_output(plant.output("y"), "y")
    return b.build(), control.ss(a, b_, c, d)


def test_plant_behind_a_hold_is_control_c2d_to_1e10():
    diagram, plant = plant_behind_a_hold(0.1)
    sys = linearize(diagram)
    expected = control.c2d(plant, 0.1, method="zoh")
    assert sys.dt == pytest.approx(0.1) and sys.nstates == 2 and sys.state_labels[0] == "held_plant/plant[0]"
    for got, want in ((sys.A, expected.A), (sys.B, expected.B), (sys.C, expected.C), (sys.D, expected.D)):
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-10)


def test_sampled_data_pi_loop_matches_c2d_and_python_control_feedback():
    T = 0.1
    b = DiagramBuilder("sampled_pi")
    error = b.add(Sum("error", "+-", width=1))
    sampler = b.add(ZeroOrderHold("sampler", T))
    pi = b.add(DiscreteStateSpace("pi", 1.0, T, 2.0, 0.5 + 2.0 * T, period_s=T))
    plant = b.add(TransferFunction("plant", [2.0], [0.5, 1.0]))
    b.connect(error.output("y"), sampler.input("u"))
    b.connect(sampler.output("y"), pi.input("u"))
    b.connect(pi.output("y"), plant.input("u"))
    b.connect(plant.output("y"), error.input("u1"))
    b.export_input(error.input("u0"), "r")
    b.export_output(plant.output("y"), "y")
    sys = linearize(b.build())
    # the controller output is held from the hit at t_k: y_k = P(z) u_k with u_k = PI(z) (r_k - y_k)
    controller = control.ss(1.0, T, 2.0, 0.5 + 2.0 * T, T)
    expected = control.feedback(control.c2d(control.tf([2.0], [0.5, 1.0]), T) * controller, 1)
    w = np.linspace(0.01, np.pi / T, 60)
    got = np.ravel(control.frequency_response(sys, w).complex)
    want = np.ravel(control.frequency_response(expected, w).complex)
    assert np.max(np.abs(got - want)) < 1e-10
    np.testing.assert_allclose(np.sort_complex(control.poles(sys)), np.sort_complex(control.poles(expected)), atol=1e-10)


@pytest.mark.parametrize("degree", [1, 2, 3, 5])
def test_moving_averages_behind_a_hold_are_the_spline_plant(degree):
    """Delays of one period are states: ZOH + d moving averages is Z{H0 M^d} of eq. (12)."""
    T = 0.5
    b = DiagramBuilder("generator")
    source = b.add(ZeroOrderHold("zoh", T, width=1)).output("y")
    for i in range(degree):
        ma = b.add(MovingAverage(f"ma{i}", T))
        b.connect(source, ma.input("u"))
        source = ma.output("y")
    b.export_input("zoh.u", "u")
    b.export_output(source, "y")
    sys = linearize(b.build())
    w = np.linspace(0.01, np.pi / T, 50)
    got = np.ravel(control.frequency_response(sys, w).complex)
    want = np.ravel(control.frequency_response(spline_plant.transfer_function(degree, T), w).complex)
    assert np.max(np.abs(got - want)) < 1e-12
    assert degree == 1 or any(name.endswith("@-1") for name in sys.state_labels)  # the moving averages' past


def test_paper_arm_loop_fed_with_control_points_is_the_spline_plant_exactly():
    """Fig. 4 with the exact model: the arm follows the generator, so p -> q at the knots is P(z)."""
    diagram = load_model("fig4_arm_inverse_dynamics").build(friction=False)
    sys = linearize(open_loop_at(diagram, "robot_with_inverse_dynamics.p"))
    assert sys.dt == pytest.approx(0.5) and sys.input_labels == ["loop_input[0]", "loop_input[1]"]
    q = [sys.output_labels.index("q[0]"), sys.output_labels.index("q[1]")]
    w = np.linspace(0.01, 2 * np.pi, 40)
    response = control.frequency_response(sys, w).complex
    want = np.ravel(control.frequency_response(spline_plant.transfer_function(3, 0.5), w).complex)
    assert np.max(np.abs(response[q[0], 0] - want)) < 1e-9 and np.max(np.abs(response[q[1], 1] - want)) < 1e-9
    assert np.max(np.abs(response[q[0], 1])) < 1e-9  # decoupled
    with_friction = linearize(open_loop_at(load_model("fig4_arm_inverse_dynamics").build(), "robot_with_inverse_dynamics.p"))
    off = np.abs(control.frequency_response(with_friction, w).complex[q[0], 0] - want)
    assert 1e-4 < np.max(off) < 0.05  # the plant's friction: close, not equal


def test_opened_rc_loop_closes_to_the_closed_loop_linearisation():
    diagram = load_model("fig2_rc").build()
    closed = linearize(diagram, time_s=18.0)
    opened = linearize(open_loop_at(diagram, "arm_loop.p"), time_s=18.0)
    ret = [i for i, n in enumerate(opened.output_labels) if n.startswith("loop_return")]
    assert opened.dt == pytest.approx(0.5) and np.allclose(opened.D[ret], 0)
    a_closed = opened.A + opened.B @ opened.C[ret]
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(a_closed)), np.sort_complex(np.linalg.eigvals(closed.A)),
                               atol=1e-9)
    # before the learning starts (t < 4 tau) the gate is closed: the loop is open, L = 0
    early = linearize(open_loop_at(diagram, "arm_loop.p"), time_s=0.0)
    ret_in = np.ix_(ret, range(early.ninputs))
    assert np.max(np.abs(control.frequency_response(early, [0.3]).complex[ret_in])) == 0


def test_linearisation_refuses_what_has_no_exact_discrete_equivalent():
    b = DiagramBuilder("delayed")
    ma = b.add(MovingAverage("ma", 0.5))
    b.export_input(ma.input("u"), "u")
    b.export_output(ma.output("y"), "y")
    with pytest.raises(DiagramError, match="continuous diagram with delayed inputs") as info:
        linearize(b.build())
    assert "delayed/ma" in str(info.value)

    b = DiagramBuilder("fractional")
    zoh = b.add(ZeroOrderHold("zoh", 0.1, width=1))
    ma = b.add(MovingAverage("ma", 0.25))
    b.connect(zoh.output("y"), ma.input("u"))
    b.export_input(zoh.input("u"), "u")
    b.export_output(ma.output("y"), "y")
    with pytest.raises(DiagramError, match=r"(?s)whole number of base periods.*fractional/ma.*0\.25") as info:
        linearize(b.build())

    b = DiagramBuilder("delay_loop")  # x' = u - x(t - 0.1): needs the whole past
    zoh = b.add(ZeroOrderHold("zoh", 0.1, width=1))
    s = b.add(Sum("s", "+-", width=1))
    x = b.add(Integrator("x"))
    delay = b.add(TransportDelay("delay", 0.1))
    b.connect(zoh.output("y"), s.input("u0"))
    b.connect(delay.output("y"), s.input("u1"))
    b.connect(s.output("y"), x.input("u"))
    b.connect(x.output("y"), delay.input("u"))
    b.export_input(zoh.input("u"), "u")
    b.export_output(x.output("y"), "y")
    with pytest.raises(DiagramError, match="unbounded history"):
        linearize(b.build())


def test_loop_opening_errors_name_the_port():
    diagram = load_model("fig2_rc").build()
    with pytest.raises(DiagramError, match="no block at the loop opening"):
        open_loop_at(diagram, "nope.u")
    with pytest.raises(DiagramError, match="no such input port"):
        open_loop_at(diagram, "arm_loop.nope")
    with pytest.raises(DiagramError, match="fed through an exported input"):
        open_loop_at(diagram, "arm_loop/generator.p")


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


def test_multirate_sampled_data_map_predicts_the_simulation():
    """demo_multirate (plant, PI at 0.1 s, monitor at 0.25 s offset 0.05 s) is linear: a perturbation of the
    plant's state evolves, hit after hit, exactly as the lifted discrete equivalent says."""
    from blockrc import SimulationOptions, simulate

    diagram = load_model("demo_multirate").build()
    sys = linearize(diagram)
    flat = diagram.flat
    hyper = sys.dt
    assert hyper == pytest.approx(0.5)
    ticks = [k for k in range(int(round(hyper / float(flat.clock.tick))))
             if any(flat.clock.hits(r, k) for r in range(len(flat.rates)))]
    hit_times = [flat.clock.to_time(k) for k in ticks]
    assert len(sys.output_labels) == 3 * len(hit_times) and sys.output_labels[:3] == ["y@0", "u@0", "y_monitor@0"]
    options = SimulationOptions(rtol=1e-11, atol=1e-13)
    base = simulate(diagram, 3 * hyper, options=options)
    ctx = diagram.create_context()
    ctx.set_continuous_state("plant", ctx.get_continuous_state("plant") + 0.01)
    moved = simulate(diagram, 3 * hyper, context=ctx, options=options)
    z = np.zeros(sys.nstates)
    z[sys.state_labels.index("demo_multirate/plant")] = 0.01
    for j in range(3):
        predicted = (sys.C @ z).reshape(len(hit_times), 3)
        times = [j * hyper + t for t in hit_times]
        for column, name in enumerate(("y", "u", "y_monitor")):
            simulated = (moved.sample(name, times) - base.sample(name, times))[:, 0]
            np.testing.assert_allclose(simulated, predicted[:, column], atol=1e-9, err_msg=f"{name}, hyperperiod {j}")
        z = sys.A @ z
