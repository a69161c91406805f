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
    ("engine", "fast"), ("engine", None), ("engine", ["auto"]), ("engine", np.array(["auto", "compiled"])),
    ("whole_run", 1), ("whole_run", "yes"), ("whole_run", None),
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
    with pytest.raises(ParameterError, match="unknown integration method for engine='interpreted'") as info:
        SimulationOptions(engine="interpreted", method="euler")
    for name in INTERPRETED_METHODS:
        assert name in info.value.context["expected"]
    with pytest.raises(ParameterError, match="did you mean 'DOP853'"):
        SimulationOptions(engine="interpreted", method="dop853")
    with pytest.raises(ParameterError, match="unknown integration method"):
        SimulationOptions(engine="interpreted", method="adams")  # a CVODES method, not a solve_ivp one


def test_the_listed_methods_are_solve_ivps():
    from scipy.integrate._ivp.ivp import METHODS  # the names solve_ivp accepts

    assert set(INTERPRETED_METHODS) == set(METHODS)


@pytest.mark.parametrize("path", ["auto", "compiled", "interpreted"])
def test_valid_options_are_accepted(path):
    names = list(INTERPRETED_METHODS) if path == "interpreted" else list(COMPILED_METHODS) + list(INTERPRETED_METHODS)
    for method in names:
        extra = {"step_s": 1e-3, "whole_run": True} if method == "rk4" else {}
        assert SimulationOptions(engine=path, method=method, **extra).method == method
    if path == "interpreted":
        assert SimulationOptions(engine=path, method=RK45).method is RK45 and issubclass(RK45, OdeSolver)
    else:
        with pytest.raises(ParameterError, match="a solver class is a method of the interpreted engine only"):
            SimulationOptions(engine=path, method=RK45)
    opts = SimulationOptions(engine=path, rtol=np.float64(1e-6), atol=1, nodes=3, max_interval_s=0.5, max_steps=10,
                             jit=True, step_s=0.01)
    assert (opts.nodes, opts.max_steps) == (3, 10)


def test_rk4_needs_a_step():
    with pytest.raises(ParameterError, match="needs a positive step"):
        SimulationOptions(whole_run=True)


def test_the_whole_run_is_its_own_switch_with_rk4_steps():
    opts = SimulationOptions(whole_run=True, step_s=1e-3)
    assert opts.method == "rk4" and opts.whole_run
    assert not SimulationOptions(method="bdf").whole_run
    with pytest.raises(ParameterError, match="fixed RK4 steps only"):
        SimulationOptions(whole_run=True, step_s=1e-3, method="bdf")
    with pytest.raises(ParameterError, match="no interpreted engine"):
        SimulationOptions(whole_run=True, step_s=1e-3, engine="interpreted")


def test_the_old_names_warn_and_still_work():
    with pytest.warns(DeprecationWarning, match=r"SimulationOptions\(path=\.\.\.\).*engine="):
        opts = SimulationOptions(path="interpreted")
    assert opts.engine == "interpreted"
    with pytest.warns(DeprecationWarning, match=r"SimulationOptions\.path.*SimulationOptions\.engine"):
        assert opts.path == "interpreted"
    with pytest.warns(DeprecationWarning, match=r"with_\(path=\.\.\.\)"):
        assert SimulationOptions().with_(path="compiled").engine == "compiled"
    with pytest.warns(DeprecationWarning, match=r"method='rk4'\) without whole_run=True"):
        rk4 = SimulationOptions(method="rk4", step_s=1e-3)
    assert rk4.whole_run and rk4 == SimulationOptions(whole_run=True, step_s=1e-3)
    with pytest.raises(TypeError, match="no field 'pth'"):
        SimulationOptions().with_(pth="compiled")
