"""SimulationOptions: every field is checked for type and range when the options are made."""

import numpy as np
import pytest
from scipy.integrate import RK45, OdeSolver

from blockrc.errors import ParameterError
from blockrc.simulation import SimulationOptions
from blockrc.simulation.options import COMPILED_METHODS, INTERPRETED_METHODS

BAD = [
    ("rtol", 0.0), ("rtol", -1e-6), ("rtol", float("nan")), ("rtol", float("inf")), ("rtol", "1e-6"), ("rtol", True),
    ("rtol", None), ("rtol", [1e-6]), ("rtol", 10**400), ("max_interval_s", 10**400), ("atol", 0), ("atol", "small"),
    ("path", "fast"), ("path", None), ("path", ["auto"]), ("path", np.array(["auto", "compiled"])),
    ("method", "euler"), ("method", 4), ("method", ["bdf"]), ("method", int),
    ("nodes", 2.5), ("nodes", 1), ("nodes", 0), ("nodes", -3), ("nodes", "17"), ("nodes", True), ("nodes", None),
    ("nodes", np.float64(17.0)),
    ("max_interval_s", 0.0), ("max_interval_s", -1.0), ("max_interval_s", float("inf")), ("max_interval_s", "1"),
    ("max_steps", 0), ("max_steps", 1.5), ("max_steps", "many"), ("max_steps", None),
    ("jit", 1), ("jit", "yes"), ("jit", None),
    ("step_s", 0.0), ("step_s", -1e-3), ("step_s", float("nan")), ("step_s", "1ms"),
]


@pytest.mark.parametrize("field, value", BAD, ids=[f"{f}={v!r}" for f, v in BAD])
def test_a_bad_field_is_a_parameter_error_naming_it(field, value):
    with pytest.raises(ParameterError) as info:
        SimulationOptions(**{field: value})
    assert field in info.value.context["parameter"]
    with pytest.raises(ParameterError):
        SimulationOptions().with_(**{field: value})  # the same checks on a changed copy


def test_nodes_must_be_an_integer():
    with pytest.raises(ParameterError, match="nodes must be an integer >= 2") as info:
        SimulationOptions(nodes=2.5)
    assert info.value.context["found"] == "2.5"
    assert SimulationOptions(nodes=np.int64(5)).nodes == 5


def test_an_unknown_method_on_the_interpreted_path_lists_the_solve_ivp_methods():
    with pytest.raises(ParameterError, match="unknown integration method for path='interpreted'") as info:
        SimulationOptions(path="interpreted", method="euler")
    for name in INTERPRETED_METHODS:
        assert name in info.value.context["expected"]
    with pytest.raises(ParameterError, match="did you mean 'DOP853'"):
        SimulationOptions(path="interpreted", method="dop853")
    with pytest.raises(ParameterError, match="unknown integration method"):
        SimulationOptions(path="interpreted", method="adams")  # a CVODES method, not a solve_ivp one


def test_the_listed_methods_are_solve_ivps():
    from scipy.integrate._ivp.ivp import METHODS  # the names solve_ivp accepts

    assert set(INTERPRETED_METHODS) == set(METHODS)


@pytest.mark.parametrize("path", ["auto", "compiled", "interpreted"])
def test_valid_options_are_accepted(path):
    names = list(INTERPRETED_METHODS) if path == "interpreted" else list(COMPILED_METHODS) + list(INTERPRETED_METHODS)
    for method in names:
        extra = {"step_s": 1e-3} if method == "rk4" else {}
        assert SimulationOptions(path=path, method=method, **extra).method == method
    if path == "interpreted":
        assert SimulationOptions(path=path, method=RK45).method is RK45 and issubclass(RK45, OdeSolver)
    else:
        with pytest.raises(ParameterError, match="a solver class is a method of the interpreted path only"):
            SimulationOptions(path=path, method=RK45)
    opts = SimulationOptions(path=path, rtol=np.float64(1e-6), atol=1, nodes=3, max_interval_s=0.5, max_steps=10,
                             jit=True, step_s=0.01)
    assert (opts.nodes, opts.max_steps) == (3, 10)


def test_rk4_needs_a_step():
    with pytest.raises(ParameterError, match="method='rk4' needs a positive step"):
        SimulationOptions(method="rk4")
