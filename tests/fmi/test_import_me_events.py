"""Model Exchange FMUs with events: indicators are witnesses, nextEventTime a time event."""

import fmpy
import numpy as np
import pytest

from blockrc import DiagramBuilder, simulate
from blockrc.errors import SimulationWarning
from blockrc.fmi import fmu_block

from test_fixtures import ball_impacts

VERSIONS = (2, 3)


def alone(block, *ports):
    b = DiagramBuilder("me")
    p = b.add(block)
    for port in ports:
        b.export_output(p.output(port), port)
    return b.build()


@pytest.mark.parametrize("version", VERSIONS)
def test_bouncing_ball_me_impacts_and_states(model_fmus, version):
    path = model_fmus[f"bouncing_ball_fmi{version}"]
    d = alone(fmu_block("ball", path, "me"), "h", "v")
    r = simulate(d, 3.0, rtol=1e-10, atol=1e-12)
    # unique instants: at rest the FMU's indicator jumps and fires once more at the same instant (E4)
    impacts = np.unique([float(e) for e in r.events if e.kind == "state"])
    expected = ball_impacts()
    assert len(impacts) == len(expected)
    assert np.max(np.abs(impacts - expected)) < 1e-8
    reference = fmpy.simulate_fmu(str(path), fmi_type="ModelExchange", stop_time=3.0, output_interval=0.01,
                                  relative_tolerance=1e-10)
    t = reference["time"]
    keep = np.r_[np.diff(t) > 0, True] & np.r_[True, np.diff(t) > 0]  # away from FMPy's double event rows
    for name in ("h", "v"):
        ours = r.sample(name, t[keep]).ravel()
        assert np.max(np.abs(ours - reference[name][keep])) < 1e-6


@pytest.mark.parametrize("version", VERSIONS)
def test_stair_me_steps_land_exactly_on_its_time_events(model_fmus, version):
    d = alone(fmu_block("stair", model_fmus[f"stair_fmi{version}"], "me"), "y")
    r = simulate(d, 1.0)
    times = [float(e) for e in r.events if e.kind == "time"]
    assert times[:4] == [0.25, 0.5, 0.75, 1.0]
    for k, t in enumerate([0.25, 0.5, 0.75]):
        before = r.sample("y", t - 1e-9)[0, 0]
        assert r.sample("y", t)[0, 0] == pytest.approx(before + 1, abs=1e-12)


@pytest.mark.parametrize("version", VERSIONS)
def test_terminating_me_fmu_ends_the_run_with_a_warning(model_fmus, version):
    block = fmu_block("clock", model_fmus[f"terminate_fmi{version}"], "me")
    d = alone(block)
    with pytest.warns(SimulationWarning, match="asked to end the simulation"):
        r = simulate(d, 1.0)
    assert r.time[-1] == pytest.approx(0.5, abs=1e-9)
    assert block.open_instances == 0
