"""Failures during a run: named block, time, remedy; results kept up to the failure."""

import casadi as ca
import numpy as np
import pytest

from blockrc import Constant, DiagramBuilder, Integrator, simulate
from blockrc.errors import NonFiniteValueError, ParameterError, SimulationError, SolverError
from blockrc.framework.block import LeafBlock


class Sqrt(LeafBlock):
    def __init__(self, name, symbolic=True):
        super().__init__(name, symbolic=symbolic)
        self.declare_input("u", 1)
        f = ca.sqrt if symbolic else np.sqrt
        self.declare_output("y", lambda t, x, u, p: f(u[0]))


class Blowup(LeafBlock):
    """x' = x^2, x(0) = 1: finite-time escape at t = 1."""

    def __init__(self, name):
        super().__init__(name)
        self.declare_continuous_state([1.0], lambda t, x, u, p: x.continuous**2)
        self.declare_output("y", lambda t, x, u, p: x.continuous, depends_on=())


def nan_diagram(symbolic=True):
    b = DiagramBuilder("nan")
    c = b.add(Constant("c", -1.0))
    i = b.add(Integrator("i", 0.5))
    s = b.add(Sqrt("root", symbolic=symbolic))
    b.connect(c.output("y"), i.input("u"))
    b.connect(i.output("y"), s.input("u"))
    return b.build()


@pytest.mark.parametrize("path", ["compiled", "interpreted"])
def test_nan_from_a_block_names_the_block_and_time(path):
    with pytest.raises(NonFiniteValueError, match=r"(?s)not finite.*block: nan/root.*port: y.*time: 0\.[5-9]") as info:
        simulate(nan_diagram(), 2.0, engine=path, max_interval_s=0.1)
    partial = info.value.partial_result
    assert partial is not None and 0.4 - 1e-12 <= partial.time[-1] <= 0.5 + 1e-12
    assert np.all(np.isfinite(partial["root.y"]))


def test_nan_is_an_arithmetic_and_simulation_error():
    with pytest.raises(ArithmeticError):
        simulate(nan_diagram(symbolic=False), 2.0, max_interval_s=0.1)
    with pytest.raises(SimulationError):
        simulate(nan_diagram(symbolic=False), 2.0, max_interval_s=0.1)


@pytest.mark.parametrize("path", ["compiled", "interpreted"])
def test_solver_failure_names_the_time_and_a_remedy(path):
    b = DiagramBuilder("esc")
    b.add(Blowup("x"))
    with pytest.raises((SolverError, NonFiniteValueError), match=r"(?s)time: .*(0\.9|1\.0)") as info:
        simulate(b.build(), 2.0, engine=path, max_interval_s=0.1)
    if isinstance(info.value, SolverError):
        assert "hint:" in str(info.value)
    assert info.value.partial_result.time[-1] >= 0.9 - 1e-12


def test_bad_options_are_named():
    with pytest.raises(ParameterError, match="unknown simulation engine"):
        simulate(nan_diagram(), 1.0, engine="fast")
    with pytest.raises(ParameterError, match="tolerances must be positive"):
        simulate(nan_diagram(), 1.0, rtol=0)
