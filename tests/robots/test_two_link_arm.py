"""Two-link arm: case data, dynamics (14), control (15)-(17)."""

import json
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from blockrc.errors import ParameterError, SymbolicError
from blockrc.robots import (
    PD_KP,
    PD_KV,
    PID_KI,
    PID_KP,
    PID_KV,
    ArmParameters,
    ArmSymbols,
    coriolis_matrix,
    forward_dynamics,
    friction_torque,
    gravity_vector,
    input_affine_form,
    inverse_dynamics_torque,
    kinetic_energy,
    mass_matrix,
    pd_law,
    pid_law,
    potential_energy,
    uncertainty_draw,
)
from blockrc.paper.case import load_case
from blockrc.splines import cyclic_control_points, periodic_bspline
from blockrc.symbolic import linearizing_controller, relative_degree, tracking_coefficients

#: The project's outside copy of the case, beside the clone (CI lays one there; a user's clone has none).
SHARED_CASE = Path(__file__).resolve().parents[2].parent / "shared" / "cases" / "paper-arm.json"
PLANT = ArmParameters.table1()
ANGLE = st.floats(-2 * np.pi, 2 * np.pi, allow_nan=False)
RATE = st.floats(-10.0, 10.0, allow_nan=False)


def array(value):
    return np.array(value, dtype=float)


def test_packaged_case_has_the_table_1_values():
    case = load_case()
    assert case["plant"] == {
        "J": [0.0115, 0.0115], "d": [0.005, 0.005], "m": [0.54, 0.54],
        "lc": [0.085, 0.085], "l": [0.3, 0.3], "g0": 9.81,
    }
    assert PLANT == ArmParameters(J=(0.0115,) * 2, d=(0.005,) * 2, m=(0.54,) * 2, lc=(0.085,) * 2, l=(0.3,) * 2, g0=9.81)
    assert ArmParameters.from_case(case) == PLANT
    load_case()["plant"]["g0"] = 0.0
    assert load_case()["plant"]["g0"] == 9.81


def test_the_old_case_readers_warn_and_still_give_the_case():
    with pytest.warns(DeprecationWarning, match="table1"):
        assert ArmParameters.from_case() == PLANT
    import blockrc.robots

    with pytest.warns(DeprecationWarning, match=r"blockrc\.robots\.load_case.*blockrc\.paper\.case\.load_case"):
        old_loader = blockrc.robots.load_case
    assert old_loader() == load_case()


@pytest.mark.skipif(
    not SHARED_CASE.exists(),
    reason="runs only where the project's outside copy of the case file exists (../shared/cases/paper-arm.json "
    "beside the clone, as in CI); a clone has none and needs none: the packaged case is checked above",
)
def test_packaged_case_equals_the_outside_copy_where_there_is_one():
    """A check of the packaging, run only when the outside copy is there (CI has it)."""
    assert load_case() == json.loads(SHARED_CASE.read_text(encoding="utf-8"))


def test_default_gains_are_the_case_gains_with_all_roots_at_minus_8():
    controller = load_case()["controller"]
    assert (PD_KP, PD_KV) == (controller["pd"]["KP"], controller["pd"]["KV"])
    assert (PID_KP, PID_KV, PID_KI) == (controller["pid"]["KP"], controller["pid"]["KV"], controller["pid"]["KI"])
    np.testing.assert_allclose(tracking_coefficients([-8] * 2), [PD_KP, PD_KV])
    np.testing.assert_allclose(tracking_coefficients([-8] * 3), [PID_KI, PID_KP, PID_KV])


def test_mass_matrix_entries_follow_the_case_equations():
    q2 = 0.7
    j, m, lc, l = 0.0115, 0.54, 0.085, 0.3
    expected = np.array([
        [2 * j + m * lc**2 + m * (l**2 + lc**2 + 2 * l * lc * np.cos(q2)), j + m * (lc**2 + l * lc * np.cos(q2))],
        [j + m * (lc**2 + l * lc * np.cos(q2)), j + m * lc**2],
    ])
    np.testing.assert_allclose(array(mass_matrix([0.3, q2], PLANT)), expected, rtol=1e-15)


@settings(max_examples=60, deadline=None)
@given(ANGLE, ANGLE)
def test_mass_matrix_is_symmetric_positive_definite(q1, q2):
    matrix = array(mass_matrix([q1, q2], PLANT))
    np.testing.assert_array_equal(matrix, matrix.T)
    assert np.all(np.linalg.eigvalsh(matrix) > 0.0)


@settings(max_examples=60, deadline=None)
@given(ANGLE, ANGLE, RATE, RATE)
def test_mdot_minus_two_c_is_skew_symmetric(q1, q2, qd1, qd2):
    q, qd = ca.SX.sym("q", 2), ca.SX.sym("qd", 2)
    m_dot = ca.jtimes(mass_matrix(q, PLANT), q, qd)
    skew = ca.Function("n", [q, qd], [m_dot - 2 * coriolis_matrix(q, qd, PLANT)])
    n = array(skew([q1, q2], [qd1, qd2]))
    np.testing.assert_allclose(n, -n.T, atol=1e-13)


def test_gravity_is_the_gradient_of_the_potential():
    q = ca.SX.sym("q", 2)
    difference = ca.Function("d", [q], [ca.jacobian(potential_energy(q, PLANT), q).T - gravity_vector(q, PLANT)])
    for point in np.random.default_rng(2).uniform(-3, 3, size=(10, 2)):
        np.testing.assert_allclose(array(difference(point)), 0.0, atol=1e-14)


def test_energy_is_conserved_without_friction_and_torque():
    arm = PLANT.without_friction()
    q, qd = ca.SX.sym("q", 2), ca.SX.sym("qd", 2)
    rhs = ca.Function("rhs", [ca.vertcat(q, qd)], [ca.vertcat(qd, forward_dynamics(q, qd, [0, 0], arm))])
    energy = ca.Function("e", [ca.vertcat(q, qd)], [kinetic_energy(q, qd, arm) + potential_energy(q, arm)])
    start = np.array([0.9, -0.4, 1.5, -2.5])
    solution = solve_ivp(lambda t, s: array(rhs(s)).ravel(), (0.0, 2.0), start, method="DOP853", rtol=1e-13, atol=1e-13)
    assert solution.success
    values = np.array([float(energy(s)) for s in solution.y.T])
    assert np.max(np.abs(values - values[0])) <= 1e-8 * abs(values[0])
    assert np.ptp(solution.y[0]) > 0.5


def test_forward_dynamics_solves_the_equation_of_motion_with_friction():
    q, qd, tau = [0.2, -1.1], [0.7, -0.3], [0.4, -0.2]
    qdd = forward_dynamics(q, qd, tau, PLANT)
    residual = (
        ca.mtimes(mass_matrix(q, PLANT), qdd) + ca.mtimes(coriolis_matrix(q, qd, PLANT), ca.DM(qd))
        + gravity_vector(q, PLANT) + friction_torque(qd, PLANT) - ca.DM(tau)
    )
    np.testing.assert_allclose(array(residual), 0.0, atol=1e-14)
    np.testing.assert_allclose(array(friction_torque(qd, PLANT)).ravel(), [0.0035, -0.0015])


def test_uncertainty_is_exactly_the_case_file_draw():
    gamma, seed = 0.1, 12
    delta = np.random.default_rng(seed).uniform(-gamma, gamma, size=(3, 2))
    np.testing.assert_array_equal(uncertainty_draw(gamma, seed), delta)
    model = PLANT.with_uncertainty(gamma, seed)
    np.testing.assert_array_equal(model.J, np.array(PLANT.J) * (1 + delta[0]))
    np.testing.assert_array_equal(model.m, np.array(PLANT.m) * (1 + delta[1]))
    np.testing.assert_array_equal(model.lc, np.array(PLANT.lc) * (1 + delta[2]))
    assert model.l == PLANT.l and model.g0 == PLANT.g0 and model.d == (0.0, 0.0)
    assert PLANT.with_uncertainty(gamma, seed) == model
    assert PLANT.with_uncertainty(0.0, seed) == PLANT.without_friction()


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: PLANT.with_uncertainty(1.0, 0), r"gamma must lie in \[0, 1\)"),
        (lambda: PLANT.with_uncertainty(-0.1, 0), "gamma"),
        (lambda: PLANT.with_uncertainty(0.1, -3), "seed"),
        (lambda: PLANT.with_uncertainty(0.1, 1.5), "seed"),
        (lambda: ArmParameters(J=(1, 1), d=(0, 0), m=(-1, 1), lc=(1, 1), l=(1, 1), g0=9.81), "positive(.|\n)*m"),
        (lambda: ArmParameters(J=(1, 1, 1), d=(0, 0), m=(1, 1), lc=(1, 1), l=(1, 1), g0=9.81), "J"),
        (lambda: mass_matrix([0.1, 0.2, 0.3], PLANT), "q must have two entries"),
        (lambda: pd_law([0, 0], [0, 0], [0], [0, 0], [0, 0]), "q_ref"),
        (lambda: ArmSymbols.from_vector(ca.SX.sym("p", 3)), "wrong type or size"),
        (lambda: input_affine_form(ca.SX.sym("x", 3), PLANT), "4 entries"),
    ],
)
def test_invalid_parameters_and_signals_raise_parameter_error(call, match):
    with pytest.raises(ParameterError, match=match):
        call()


def test_mixing_sx_and_mx_raises_symbolic_error():
    with pytest.raises(SymbolicError, match="must not mix"):
        mass_matrix(ca.MX.sym("q", 2), ArmSymbols.create(kind=ca.SX))


@pytest.mark.parametrize("kind", [ca.SX, ca.MX])
def test_symbolic_parameters_give_the_numeric_dynamics(kind):
    p = ArmSymbols.create(kind=kind)
    q, qd, tau = kind.sym("q", 2), kind.sym("qd", 2), kind.sym("tau", 2)
    function = ca.Function("fd", [q, qd, tau, p.vector], [forward_dynamics(q, qd, tau, p)])
    point = ([0.3, -0.8], [1.2, 0.4], [0.1, 0.05])
    np.testing.assert_allclose(
        array(function(*point, PLANT.to_vector())), array(forward_dynamics(*point, PLANT)), rtol=1e-13
    )


def test_arm_outputs_have_relative_degree_two_two():
    x = ca.SX.sym("x", 4)
    for point in np.random.default_rng(5).uniform(-3, 3, size=(4, 4)):
        assert relative_degree(*input_affine_form(x, PLANT), x, point) == (2, 2)


def test_linearizing_controller_is_inverse_dynamics_plus_pd():
    arm = PLANT.without_friction()
    x = ca.SX.sym("x", 4)
    controller = linearizing_controller(*input_affine_form(x, arm), x, [-8.0, -8.0])
    rng = np.random.default_rng(9)
    for _ in range(5):
        q, qd, ref = rng.uniform(-2, 2, 2), rng.uniform(-2, 2, 2), rng.uniform(-2, 2, (2, 3))
        u = array(controller(np.concatenate([q, qd]), ref.ravel()))
        v = pd_law(q, qd, ref[:, 0], ref[:, 1], ref[:, 2])
        np.testing.assert_allclose(u, array(inverse_dynamics_torque(q, qd, v, arm)), rtol=1e-10, atol=1e-12)


def test_pid_law_adds_the_integral_term():
    args = ([0.1, 0.2], [0.3, 0.4], [0.5, 0.6], [0.7, 0.8], [0.9, 1.0])
    pid = array(pid_law(*args, error_integral=[0.01, -0.02]))
    pd = array(pd_law(*args, kp=PID_KP, kv=PID_KV))
    np.testing.assert_allclose(pid, pd + PID_KI * np.array([[0.01], [-0.02]]), rtol=1e-15)
    v = array(pd_law([0.1, 0.2], [0.3, 0.4], [0.5, 0.6], [0.7, 0.8], [0.9, 1.0]))
    np.testing.assert_allclose(v.ravel(), [0.9 + 16 * 0.4 + 64 * 0.4, 1.0 + 16 * 0.4 + 64 * 0.4])


def test_closed_loop_error_on_the_exact_arm_obeys_equation_10():
    """Exact frictionless arm, spline reference: e'' + 16 e' + 64 e = 0."""
    arm = PLANT.without_friction()
    x = ca.SX.sym("x", 4)
    f, g, h = input_affine_form(x, arm)
    controller = linearizing_controller(f, g, h, x, [-8.0, -8.0])
    yref = ca.SX.sym("yref", 6)
    rhs = ca.Function("rhs", [x, yref], [f + ca.mtimes(g, controller(x, yref))])
    case = load_case()["reference"]
    spline = periodic_bspline(cyclic_control_points(case["via_points"], 3), 3, case["T"])

    def reference(t):
        return np.stack([spline(t, 0), spline(t, 1), spline(t, 2)], axis=-1)

    e0, e0_dot = np.array([0.04, -0.03]), np.array([0.2, 0.1])
    start = np.concatenate([spline(0.0) - e0, spline(0.0, 1) - e0_dot])
    solution = solve_ivp(
        lambda t, s: array(rhs(s, reference(t).ravel())).ravel(), (0.0, 1.5), start,
        method="DOP853", rtol=1e-12, atol=1e-13, dense_output=True,
    )
    assert solution.success
    t = np.linspace(0.0, 1.5, 31)
    error = spline(t) - solution.sol(t)[:2]
    analytic = (e0[:, None] + (e0_dot + 8 * e0)[:, None] * t) * np.exp(-8 * t)
    np.testing.assert_allclose(error, analytic, atol=1e-8)
