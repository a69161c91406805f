"""Small blocks written for the framework tests (independent of the library)."""

import casadi as ca
import pytest

from blockrc.framework.block import LeafBlock


class Counter(LeafBlock):
    """Periodic counter: y_k = number of earlier hits; x_{k+1} = x_k + 1."""

    def __init__(self, name, period, offset=0):
        super().__init__(name)
        self.declare_discrete_state([0.0])
        self.declare_periodic_update(period, offset, lambda t, x, u, p: x.discrete + 1)
        self.declare_output("y", lambda t, x, u, p: x.discrete, depends_on=())


class UnitDelayT(LeafBlock):
    """y_k = x_k, x_{k+1} = u_k (a test copy of the unit delay)."""

    def __init__(self, name, period, x0=0.0):
        super().__init__(name)
        self.declare_input("u", 1)
        self.declare_discrete_state([x0])
        self.declare_periodic_update(period, 0, lambda t, x, u, p: u[0])
        self.declare_output("y", lambda t, x, u, p: x.discrete, depends_on=())


class Clock(LeafBlock):
    def __init__(self, name):
        super().__init__(name)
        self.declare_output("y", lambda t, x, u, p: t, depends_on=())


class Pendulum(LeafBlock):
    """theta'' = -g/l sin(theta) - c theta' + u."""

    calls = 0

    def __init__(self, name, theta0=1.0, symbolic=True):
        super().__init__(name, symbolic=symbolic)
        self.declare_input("u", 1)
        self.declare_parameter("g_over_l", 9.81)
        self.declare_parameter("c", 0.3)
        sin = ca.sin if symbolic else __import__("numpy").sin

        def deriv(t, x, u, p):
            Pendulum.calls += 1
            th, om = x.continuous[0], x.continuous[1]
            acc = -p["g_over_l"] * sin(th) - p["c"] * om + u[0][0]
            return ca.vertcat(om, acc) if symbolic else [om, acc]

        self.declare_continuous_state([theta0, 0.0], deriv)
        self.declare_output("theta", lambda t, x, u, p: x.continuous[0], depends_on=())


@pytest.fixture
def blocks():
    return {"Counter": Counter, "UnitDelay": UnitDelayT, "Clock": Clock, "Pendulum": Pendulum}
