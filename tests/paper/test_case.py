"""PaperCase: the case file's numbers and the knot-span variant of Fig. 9."""

import numpy as np
import pytest

from blockrc.errors import ParameterError
from blockrc.paper import PaperCase


def test_case_file_numbers():
    case = PaperCase.from_file()
    assert case.via_points.shape == (2, 9)
    assert (case.knot_span_s, case.degree, case.fir_r, case.cycles, case.rc_on_cycle, case.kp) == (0.5, 3, 4, 10, 5, 1.0)
    assert case.period_s == pytest.approx(4.5) and case.lag == 2
    assert len(case.sweep_gamma) == 11 and len(case.sweep_T) == 7 and case.sweep_draws == 5


@pytest.mark.parametrize("T", [0.2, 0.35, 0.5])
def test_with_knot_span_keeps_the_via_points_and_scales_the_period(T):
    case = PaperCase.from_file()
    other = case.with_knot_span(T)
    assert other.knot_span_s == T and other.period_s == pytest.approx(9 * T)
    np.testing.assert_array_equal(other.via_points, case.via_points)
    # control points depend on the via-points only, not on T
    np.testing.assert_array_equal(other.exact_control_points, case.exact_control_points)
    assert case.knot_span_s == 0.5  # the original is unchanged


@pytest.mark.parametrize("bad", [0.0, -0.5, float("nan"), "fast"])
def test_with_knot_span_rejects_non_positive_spans(bad):
    with pytest.raises(ParameterError, match="knot span"):
        PaperCase.from_file().with_knot_span(bad)


def test_without_friction_zeroes_only_the_friction():
    case = PaperCase.from_file()
    smooth = case.without_friction()
    assert smooth.plant.d == (0.0, 0.0) and case.plant.d == (0.005, 0.005)
    assert smooth.plant.J == case.plant.J and smooth.plant.m == case.plant.m
