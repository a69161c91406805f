"""One sanitiser for every identifier blockrc makes from a name."""

import pytest

from blockrc.framework.names import identifier
from blockrc.simulation.block_functions import function_name


@pytest.mark.parametrize("name, expected", [
    ("tau[1]", "tau_1_"), ("  arm.q ", "arm_q"), ("3rd", "_3rd"), ("", "_"), ("_x", "_x"), ("a b", "a_b"),
    ("ünï", "_n_"),
])
def test_each_other_character_becomes_an_underscore(name, expected):
    assert identifier(name) == expected
    assert identifier(name).isidentifier()


@pytest.mark.parametrize("name, expected", [
    ("fig2 rc", "fig2_rc"), ("__a--b__", "a_b"), ("2link", "m_2link"), ("***", "m"), ("rc/ma2", "rc_ma2"),
])
def test_squeezed_identifiers_as_fmu_model_identifiers(name, expected):
    assert identifier(name, prefix="m_", squeeze=True) == expected


def test_casadi_function_names_of_block_paths():
    assert function_name("rc/generator/ma2", "output_y") == "rc_generator_ma2_output_y"
    assert function_name("1st", "y") == "b_1st_y"
    assert function_name("a__b", "x") == "a_b_x"
