"""The B-spline generator against scipy's BSpline (paper §2.1)."""

import numpy as np
import pytest

from blockrc import DiagramBuilder, SequenceSource, simulate
from blockrc.errors import ParameterError
from blockrc.paper import PaperCase
from blockrc.splines import periodic_bspline
from blockrc.systems import bspline_generator, derivative_names


def generator_diagram(case, control_points, degree):
    hold = np.roll(control_points, -((degree + 1) // 2), axis=1)
    b = DiagramBuilder("g")
    src = b.add(SequenceSource("cp", hold, case.knot_span_s))
    gen = b.add(bspline_generator("gen", degree, case.knot_span_s, 2, hold))
    b.connect(src.output("y"), gen.input("p"))
    for name in gen.output_names:
        b.export_output(gen.output(name), name)
    return b.build()


@pytest.mark.parametrize("degree", [1, 3, 5])
def test_generator_equals_scipy_bspline_with_all_derivatives(degree):
    case = PaperCase.from_file()
    from blockrc.splines import cyclic_control_points

    cp = cyclic_control_points(case.via_points, degree)
    d = generator_diagram(case, cp, degree)
    r = simulate(d, 2 * case.period_s, rtol=1e-12, atol=1e-13)
    ref = periodic_bspline(cp, degree, case.knot_span_s)
    t = np.linspace(0.0, 2 * case.period_s, 997)
    for i, name in enumerate(derivative_names(degree)):
        expected = np.asarray(ref.derivative(i)(t) if i else ref(t)).T
        got = r.sample(name, t)
        scale = max(1.0, np.max(np.abs(expected)))
        assert np.max(np.abs(got - expected)) < 1e-10 * scale, (name, np.max(np.abs(got - expected)))


def test_generator_passes_through_every_via_point_from_t0():
    case = PaperCase.from_file()
    d = generator_diagram(case, case.exact_control_points, 3)
    r = simulate(d, case.period_s, rtol=1e-12, atol=1e-13)
    t_k = np.arange(case.n_points) * case.knot_span_s
    assert np.max(np.abs(r.sample("q", t_k) - case.via_points.T)) < 1e-10


def test_generator_at_rest_starts_from_zero():
    b = DiagramBuilder("g")
    src = b.add(SequenceSource("cp", [[1.0]], 0.5, cyclic=False))
    gen = b.add(bspline_generator("gen", 3, 0.5, 1))
    b.connect(src.output("y"), gen.input("p"))
    b.export_output(gen.output("q"), "q")
    r = simulate(b.build(), 3.0, rtol=1e-12, atol=1e-13)
    # a unit step through H0 M^3 is the integral of the quadratic cardinal B-spline N_2
    # (support [0, 3] spans): 1/6 after one span, 5/6 after two, 1 from three on
    assert r.sample("q", 0.0)[0, 0] == 0.0
    assert r.sample("q", 2.0)[0, 0] == pytest.approx(1.0, abs=1e-9)
    assert r.sample("q", 1.0)[0, 0] == pytest.approx(5 / 6, abs=1e-9)
    assert r.sample("q", 0.5)[0, 0] == pytest.approx(1 / 6, abs=1e-9)
    assert r.sample("q", 1.5)[0, 0] == pytest.approx(1.0, abs=1e-9)


def test_generator_checks_its_arguments():
    with pytest.raises(ParameterError, match="degree"):
        bspline_generator("g", 0, 0.5, 2)
    with pytest.raises(ParameterError, match=r"(?s)initial_sequence must have shape.*expected: \(2, N\)"):
        bspline_generator("g", 3, 0.5, 2, np.zeros((3, 9)))
