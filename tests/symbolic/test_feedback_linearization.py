"""Lie derivatives, relative degree, decoupling, eq. (8)-(9)."""

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from blockrc.errors import ParameterError, SymbolicError
from blockrc.symbolic import (
    decoupling_matrix,
    decoupling_matrix_at,
    lie_derivative,
    linearizing_controller,
    relative_degree,
    tracking_coefficients,
)

A_GRAVITY, B_DAMPING, C_GAIN = 9.81, 0.3, 2.0
POINTS = np.random.default_rng(7).uniform(-2.0, 2.0, size=(5, 3))


def pendulum(kind):
    """theta'' = -a sin theta - b theta' + c u, y = theta."""
    x = kind.sym("x", 2)
    f = ca.vertcat(x[1], -A_GRAVITY * ca.sin(x[0]) - B_DAMPING * x[1])
    g = ca.vertcat(0, C_GAIN)
    return f, g, x[0], x


def chain():
    """x' = (x2, x3 + x1^2, -x1^3 + (2 + cos x1) u), y = x1."""
    x = ca.SX.sym("x", 3)
    f = ca.vertcat(x[1], x[2] + x[0] ** 2, -x[0] ** 3)
    g = ca.vertcat(0, 0, 2 + ca.cos(x[0]))
    return f, g, x[0], x


def value(expression, x, point):
    return np.array(ca.Function("v", [x], [expression])(point), dtype=float)


@pytest.mark.parametrize("kind", [ca.SX, ca.MX])
def test_pendulum_lie_derivatives_equal_the_hand_derived_ones(kind):
    f, g, h, x = pendulum(kind)
    for theta, omega, _ in POINTS:
        point = [theta, omega]
        assert value(lie_derivative(h, f, x, 0), x, point) == pytest.approx(theta)
        assert value(lie_derivative(h, f, x), x, point) == pytest.approx(omega)
        second = -A_GRAVITY * np.sin(theta) - B_DAMPING * omega
        assert value(lie_derivative(h, f, x, 2), x, point) == pytest.approx(second, rel=1e-14)
        assert value(lie_derivative(h, g, x), x, point) == pytest.approx(0.0, abs=0)
        assert value(lie_derivative(lie_derivative(h, f, x), g, x), x, point) == pytest.approx(C_GAIN)


def test_chain_lie_derivatives_equal_the_hand_derived_ones():
    f, g, h, x = chain()
    for x1, x2, x3 in POINTS:
        point = [x1, x2, x3]
        assert value(lie_derivative(h, f, x, 2), x, point) == pytest.approx(x3 + x1**2)
        third = 2 * x1 * x2 - x1**3
        assert value(lie_derivative(h, f, x, 3), x, point) == pytest.approx(third, rel=1e-14)
        gain = value(lie_derivative(lie_derivative(h, f, x, 2), g, x), x, point)
        assert gain == pytest.approx(2 + np.cos(x1), rel=1e-14)


def test_lie_derivative_of_a_vector_along_a_matrix_of_fields():
    x = ca.SX.sym("x", 2)
    h = ca.vertcat(x[0] * x[1], x[1])
    g = ca.horzcat(ca.vertcat(1, 0), ca.vertcat(0, x[0]))
    expected = np.array([[2.0, 3.0 * 3.0], [0.0, 3.0]])
    np.testing.assert_allclose(value(lie_derivative(h, g, x), x, [3.0, 2.0]), expected)


def test_relative_degrees_of_the_pendulum_and_the_chain():
    assert relative_degree(*pendulum(ca.SX), [0.3, -0.1]) == (2,)
    assert relative_degree(*pendulum(ca.MX), [0.3, -0.1]) == (2,)
    assert relative_degree(*chain(), [0.1, 0.2, 0.3]) == (3,)


def test_relative_degree_not_defined_at_x0_names_output_point_and_order():
    x = ca.SX.sym("x", 2)
    f, g = ca.vertcat(x[1], 0), ca.vertcat(0, x[0])
    with pytest.raises(SymbolicError, match=r"not defined at x0(.|\n)*output: 0(.|\n)*x0: \[0.0, 0.0\](.|\n)*order: 2"):
        relative_degree(f, g, x[0], x, [0.0, 0.0])
    assert relative_degree(f, g, x[0], x, [0.5, 0.0]) == (2,)


def test_output_unreachable_from_the_input_reports_the_max_order_tried():
    x = ca.SX.sym("x", 2)
    with pytest.raises(SymbolicError, match=r"no relative degree(.|\n)*output: 0(.|\n)*max_order_tried: 2"):
        relative_degree(ca.vertcat(x[1], 0), ca.vertcat(1, 0), x[1], x, [1.0, 2.0])


def test_second_output_without_relative_degree_is_named():
    x = ca.SX.sym("x", 3)
    f = ca.vertcat(x[1], 0, 0)
    g = ca.horzcat(ca.vertcat(0, 1, 0), ca.vertcat(0, 1, 0))
    with pytest.raises(SymbolicError, match=r"output: 1"):
        relative_degree(f, g, ca.vertcat(x[0], x[2]), x, [0.0, 0.0, 0.0])


def test_singular_decoupling_matrix_reports_determinant_and_condition_number():
    x = ca.SX.sym("x", 2)
    f, g = ca.SX.zeros(2, 1), ca.DM([[1.0, 1.0], [1.0, 1.0]])
    with pytest.raises(SymbolicError, match=r"singular at x0(.|\n)*determinant: 0.0(.|\n)*condition_number"):
        relative_degree(f, g, x, x, [0.0, 0.0])
    with pytest.raises(SymbolicError, match="singular"):
        decoupling_matrix_at(f, g, x, x, [1.0, 1.0])


def test_decoupling_matrix_is_diagonal_for_two_decoupled_pendulums():
    x = ca.SX.sym("x", 4)
    f = ca.vertcat(x[1], -ca.sin(x[0]), x[3], -ca.sin(x[2]))
    g = ca.horzcat(ca.vertcat(0, 2, 0, 0), ca.vertcat(0, 0, 0, 3))
    h = ca.vertcat(x[0], x[2])
    np.testing.assert_allclose(decoupling_matrix_at(f, g, h, x, np.zeros(4)), np.diag([2.0, 3.0]))
    assert decoupling_matrix(f, g, h, x).shape == (2, 2)
    assert relative_degree(f, g, h, x, np.zeros(4)) == (2, 2)
    explicit = ca.Function("q", [x], [decoupling_matrix(f, g, h, x, relative_degrees=(2, 2))])
    np.testing.assert_allclose(np.array(explicit(np.ones(4))), np.diag([2.0, 3.0]))
    with pytest.raises(ParameterError, match="invalid relative degrees"):
        decoupling_matrix(f, g, h, x, relative_degrees=(0, 2))


@pytest.mark.parametrize(
    "call, error, match",
    [
        (lambda x: relative_degree(x[1], ca.vertcat(0, 1), x[0], x, [0, 0]), ParameterError, "n x 1"),
        (lambda x: relative_degree(ca.vertcat(x[1], 0), ca.vertcat(0, 1), x, x, [0, 0]), ParameterError, "square"),
        (lambda x: relative_degree(ca.vertcat(x[1], 0), ca.vertcat(0, 1), x[0], x, [0]), ParameterError, "x0"),
        (lambda x: relative_degree(ca.vertcat(x[1], 0), ca.vertcat(0, 1), x[0], 2 * x, [0, 0]), SymbolicError, "pure"),
        (lambda x: lie_derivative(x[0], ca.MX.sym("f", 2), x), SymbolicError, "different CasADi types"),
        (lambda x: lie_derivative(x[0], x, x, -1), ParameterError, "order"),
        (lambda x: lie_derivative(x[0], x, np.zeros(2)), SymbolicError, "CasADi symbol"),
    ],
)
def test_malformed_systems_raise_named_errors(call, error, match):
    with pytest.raises(error, match=match):
        call(ca.SX.sym("x", 2))


def test_free_parameter_symbols_are_reported():
    x, a = ca.SX.sym("x", 2), ca.SX.sym("a")
    with pytest.raises(SymbolicError, match="depend on x only"):
        relative_degree(ca.vertcat(x[1], 0), ca.vertcat(0, a), x[0], x, [0, 0])


def test_tracking_coefficients_are_np_poly_of_the_roots():
    np.testing.assert_allclose(tracking_coefficients([-8, -8]), [64.0, 16.0])
    np.testing.assert_allclose(tracking_coefficients([-8, -8, -8]), [512.0, 192.0, 24.0])
    np.testing.assert_allclose(tracking_coefficients([-1 + 2j, -1 - 2j]), [5.0, 2.0])
    with pytest.raises(ParameterError, match="conjugate pairs"):
        tracking_coefficients([-1 + 2j, -3])


def test_siso_controller_places_the_chain_output_on_the_chosen_dynamics():
    """With eq. (8)-(9), y''' = L_f^3 h + L_g L_f^2 h u equals v."""
    f, g, h, x = chain()
    poles = [-2.0, -3.0, -4.0]
    controller = linearizing_controller(f, g, h, x, poles)
    assert controller.name() == "fl_controller"
    assert controller.name_in() == ["x", "yref_derivs"] and controller.name_out() == ["u"]
    alpha = tracking_coefficients(poles)
    rng = np.random.default_rng(3)
    for _ in range(5):
        point, yref = rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 4)
        u = float(controller(point, yref))
        x1, x2, x3 = point
        outputs = [x1, x2, x3 + x1**2]
        v = yref[3] + sum(alpha[k] * (yref[k] - outputs[k]) for k in range(3))
        achieved = 2 * x1 * x2 - x1**3 + (2 + np.cos(x1)) * u
        assert achieved == pytest.approx(v, rel=1e-12, abs=1e-12)


def test_pendulum_closed_loop_error_obeys_equation_10():
    f, g, h, x = pendulum(ca.MX)
    controller = linearizing_controller(f, g, h, x, [-8.0, -8.0], x0=[0.1, 0.0])
    rhs = ca.Function("rhs", [x, controller.mx_in(1)], [f + g * controller(x, controller.mx_in(1))])

    def reference(t):
        return np.array([0.4 * np.sin(2 * t), 0.8 * np.cos(2 * t), -1.6 * np.sin(2 * t)])

    e0, e0_dot = 0.05, -0.2
    start = np.array([-e0, 0.8 - e0_dot])
    solution = solve_ivp(
        lambda t, s: np.array(rhs(s, reference(t))).ravel(), (0.0, 1.5), start, method="DOP853",
        rtol=1e-12, atol=1e-13, dense_output=True,
    )
    t = np.linspace(0.0, 1.5, 61)
    error = 0.4 * np.sin(2 * t) - solution.sol(t)[0]
    np.testing.assert_allclose(error, (e0 + (e0_dot + 8 * e0) * t) * np.exp(-8 * t), atol=1e-9)


def test_mx_and_sx_controllers_agree():
    c_sx = linearizing_controller(*pendulum(ca.SX), [-8, -8])
    c_mx = linearizing_controller(*pendulum(ca.MX), [-8, -8])
    assert float(c_sx([0.3, 0.2], [1, 2, 3])) == pytest.approx(float(c_mx([0.3, 0.2], [1, 2, 3])), rel=1e-14)


def test_per_output_poles_and_wrong_pole_counts():
    x = ca.SX.sym("x", 3)
    f = ca.vertcat(x[1], -x[0], 0)
    g = ca.horzcat(ca.vertcat(0, 1, 0), ca.vertcat(0, 0, 1))
    h = ca.vertcat(x[0], x[2])
    controller = linearizing_controller(f, g, h, x, [[-2.0, -3.0], [-5.0]])
    assert controller.size1_in(1) == 5
    u = np.array(controller([0.1, 0.2, 0.3], [1, 2, 3, 4, 5])).ravel()
    v1 = 3 + 5 * (2 - 0.2) + 6 * (1 - 0.1)
    np.testing.assert_allclose(u, [v1 + 0.1, 5 + 5 * (4 - 0.3)])
    with pytest.raises(ParameterError, match="relative degree"):
        linearizing_controller(f, g, h, x, [-8.0, -8.0])
