"""The fixture FMUs themselves, proven with FMPy alone: valid, and right against closed forms.

Each fixture model (``tests/fmi/fixtures/<model>.c`` on the shared FMI glue) is
checked with ``fmpy.validation.validate_fmu`` and run with
``fmpy.simulate_fmu``, Model Exchange and Co-Simulation, FMI 2 and FMI 3, so the
blockrc tests that use them compare against something known to be right.
"""

from __future__ import annotations

import fmpy
import numpy as np
import pytest
from fmpy.validation import validate_fmu

VERSIONS = (2, 3)
KINDS = ("ModelExchange", "CoSimulation")
G, E, H0, V_MIN = 9.81, 0.7, 1.0, 0.1


def ball_impacts():
    """Closed-form impact times of the bouncing ball until it comes to rest."""
    t1 = np.sqrt(2 * H0 / G)
    times, speed = [t1], G * t1
    while E * speed >= V_MIN:
        speed *= E
        times.append(times[-1] + 2 * speed / G)
    return np.array(times)


def ball_height(t):
    """Closed-form height at time t (the ball at rest after the last impact)."""
    impacts = ball_impacts()
    if t < impacts[0]:
        return H0 - 0.5 * G * t * t
    k = np.searchsorted(impacts, t, side="right") - 1
    if k == len(impacts) - 1:
        return 0.0
    speed = G * impacts[0] * E ** (k + 1)
    s = t - impacts[k]
    return speed * s - 0.5 * G * s * s


def simulate(path, kind, **options):
    options.setdefault("relative_tolerance", 1e-10)
    return fmpy.simulate_fmu(str(path), fmi_type=kind, **options)


@pytest.mark.parametrize("version", VERSIONS)
@pytest.mark.parametrize("model", ["bouncing_ball", "stair", "terminate", "feedthrough", "discrete_types"])
def test_fixture_is_valid(model_fmus, model, version):
    assert validate_fmu(str(model_fmus[f"{model}_fmi{version}"])) == []
    md = fmpy.read_model_description(str(model_fmus[f"{model}_fmi{version}"]), validate=True)
    assert md.modelExchange is not None and md.coSimulation is not None


@pytest.mark.parametrize("version", VERSIONS)
def test_bouncing_ball_me_impacts_match_the_closed_form(model_fmus, version):
    result = simulate(model_fmus[f"bouncing_ball_fmi{version}"], "ModelExchange", stop_time=3.0, output_interval=0.01)
    t, v = result["time"], result["v"]
    at_event = np.flatnonzero((np.diff(t) == 0) & (np.diff(v) > 0))  # FMPy records before and after each event
    expected = ball_impacts()
    assert len(at_event) == len(expected) == 11
    np.testing.assert_allclose(t[at_event], expected, rtol=0, atol=1e-7)
    assert result["h"][-1] == 0.0 and result["v"][-1] == 0.0  # at rest after the last impact


@pytest.mark.parametrize("version", VERSIONS)
def test_bouncing_ball_cs_is_exact_at_communication_points(model_fmus, version):
    result = simulate(model_fmus[f"bouncing_ball_fmi{version}"], "CoSimulation", stop_time=3.0, output_interval=0.01)
    expected = np.array([ball_height(t) for t in result["time"]])
    np.testing.assert_allclose(result["h"], expected, rtol=0, atol=1e-12)
    assert np.min(result["h"]) >= 0.0 and np.max(result["h"][result["time"] > 0.46]) < 0.5  # it bounced


@pytest.mark.parametrize("version", VERSIONS)
def test_stair_me_steps_exactly_at_its_time_events(model_fmus, version):
    result = simulate(model_fmus[f"stair_fmi{version}"], "ModelExchange", stop_time=1.0, output_interval=0.1)
    t, y = result["time"], result["y"]
    jumps = np.flatnonzero(np.diff(y) != 0)
    np.testing.assert_array_equal(t[jumps], [0.25, 0.5, 0.75, 1.0])  # exactly, not just near
    np.testing.assert_array_equal(t[jumps + 1], [0.25, 0.5, 0.75, 1.0])  # before and after at the same instant
    np.testing.assert_array_equal(y[jumps + 1], [1.0, 2.0, 3.0, 4.0])
    np.testing.assert_array_equal(result["n"][jumps + 1], [1, 2, 3, 4])
    # x' = y: x(1) = 0.25 (0 + 1 + 2 + 3)
    np.testing.assert_allclose(result["x"][-1], 1.5, atol=1e-9)


@pytest.mark.parametrize("version", VERSIONS)
def test_stair_cs_counts_steps_inside_communication_steps(model_fmus, version):
    result = simulate(model_fmus[f"stair_fmi{version}"], "CoSimulation", stop_time=1.0, output_interval=0.1)
    t = result["time"]
    n = np.floor(t / 0.25 + 1e-9)
    np.testing.assert_array_equal(result["y"], n)
    x = 0.25 * n * (n - 1) / 2 + n * (t - 0.25 * n)
    np.testing.assert_allclose(result["x"], x, atol=1e-12)


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("version", VERSIONS)
def test_terminate_ends_the_run_at_t_stop(model_fmus, version, kind):
    result = simulate(model_fmus[f"terminate_fmi{version}"], kind, stop_time=1.0, output_interval=0.01)
    assert result["time"][-1] == pytest.approx(0.5, abs=1e-12)
    assert result["x"][-1] == pytest.approx(0.5, abs=1e-9)


def _inputs(names_and_types, rows):
    dtype = [("time", np.float64)] + list(names_and_types)
    return np.array([tuple(r) for r in rows], dtype=dtype)


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("version", VERSIONS)
def test_feedthrough_follows_its_input_at_once(model_fmus, version, kind):
    """y = x + k u with u = 0.25 from t = 0: y(0) = k u = 0.5, then x rises to u."""
    signals = _inputs([("u", np.float64)], [(0.0, 0.25), (2.0, 0.25)])
    result = simulate(model_fmus[f"feedthrough_fmi{version}"], kind, stop_time=2.0, output_interval=0.01, input=signals)
    t, y = result["time"], result["y"]
    expected = 0.25 * (1 - np.exp(-t / 0.5)) + 2.0 * 0.25
    np.testing.assert_allclose(y, expected, atol=1e-8 if kind == "ModelExchange" else 1e-12)
    assert y[0] == 0.5


def test_feedthrough_interpolates_its_input_with_derivatives(model_fmus, tmp_path):
    """FMI 2 CS with fmi2SetRealInputDerivatives: a ramp input u = t is followed exactly.

    Driven through FMPy's ``FMU2Slave`` directly (``simulate_fmu(set_input_derivatives=True)``
    of FMPy 0.3 sizes its derivative buffer for nine inputs)."""
    path = str(model_fmus["feedthrough_fmi2"])
    md = fmpy.read_model_description(path)
    fmu = fmpy.fmi2.FMU2Slave(guid=md.guid, unzipDirectory=fmpy.extract(path, unzipdir=str(tmp_path)),
                              modelIdentifier=md.coSimulation.modelIdentifier, instanceName="ramp")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    h, y = 0.1, []
    for k in range(20):
        fmu.setReal([1], [k * h])
        fmu.setRealInputDerivatives([1], [1], [1.0])
        fmu.doStep(k * h, h)
        y.append(fmu.getReal([2])[0])
    fmu.terminate()
    fmu.freeInstance()
    t = h * np.arange(1, 21)
    x = t - 0.5 + 0.5 * np.exp(-t / 0.5)  # x' = (t - x) / T, x(0) = 0
    np.testing.assert_allclose(y, x + 2.0 * t, atol=1e-12)  # y = x + k u(t), u extrapolated to t


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("version", VERSIONS)
def test_discrete_types_pass_values_through(model_fmus, version, kind):
    int_type = np.int32
    signals = _inputs(
        [("count_in", int_type), ("enable", np.bool_), ("mode", int_type)],
        [(0.0, 2, True, 2), (0.5, 2, True, 2), (0.5, -1, False, 3), (1.0, -1, False, 3)],
    )
    result = simulate(model_fmus[f"discrete_types_fmi{version}"], kind, stop_time=1.0, output_interval=0.1, input=signals,
                      start_values={"gain": 4, "invert": True, "label": "hello"})
    early, late = result[result["time"] < 0.45], result[result["time"] > 0.55]
    assert set(early["count_out"]) == {8} and set(late["count_out"]) == {-4}  # gain * count_in
    assert set(early["active"]) == {False} and set(late["active"]) == {True}  # enable != invert
    assert set(early["next_mode"]) == {3} and set(late["next_mode"]) == {1}  # mode % 3 + 1
    assert set(early["value"]) == {4.5} and set(late["value"]) == {-2.5}  # offset + count_in * mode
    assert set(result["label_length"]) == {5}
    if kind == "CoSimulation":
        np.testing.assert_array_equal(result["steps"], np.arange(len(result)))
    if version == 3:
        assert set(result["blob_sum"]) == {258}
