"""SimulationResult reads like python-control's time responses; CSV, pandas, sampling, errors."""

import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from blockrc import Constant, DiagramBuilder, Integrator, ZeroOrderHold, simulate
from blockrc.blocks import Gain
from blockrc.errors import ParameterError, UnknownPortError

README = Path(__file__).resolve().parents[2] / "README.md"


def ramp(width: int = 1):
    b = DiagramBuilder("ramp")
    rate = b.add(Constant("rate", [2.0] * width if width > 1 else 2.0))
    x = b.add(Integrator("x", [0.0] * width))
    sampler = b.add(ZeroOrderHold("sampler", 0.1))
    double = b.add(Gain("double", 2.0))
    b.connect(rate.output("y"), x.input("u"))
    b.connect(x.output("y"), sampler.input("u"))
    b.connect(x.output("y"), double.input("u"))
    b.export_output(sampler.output("y"), "y")
    b.export_output(double.output("y"), "z")
    return b.build()


def test_readme_python_example_writes_y_into_its_csv(tmp_path, monkeypatch):
    """The README's example, run as written (without its drawing line, which needs dot)."""
    code = re.search(r"## Using it from Python\n\n```python\n(.*?)```", README.read_text(), re.S).group(1)
    assert "result.to_csv(\"ramp.csv\")" in code
    monkeypatch.chdir(tmp_path)
    lines = [line for line in code.splitlines() if not line.startswith("render(")]
    namespace: dict = {}
    exec("\n".join(lines), namespace)  # noqa: S102 - the documented example itself
    frame = pd.read_csv(tmp_path / "ramp.csv")
    assert list(frame.columns[:2]) == ["time", "y"]
    assert frame["y"].iloc[-1] == pytest.approx(2.0) and (tmp_path / "ramp.png").stat().st_size > 0
    assert "ramp/x.y" in frame.columns and "ramp/sampler.y" in frame.columns


def test_python_control_style_arrays_and_labels():
    r = simulate(ramp(2), 1.0)
    assert r.output_names == ["y", "z"] and r.output_labels == ["y[0]", "y[1]", "z[0]", "z[1]"]
    assert r.outputs.shape == (4, r.time.size)  # signals by rows, as python-control
    np.testing.assert_array_equal(r.outputs[:2].T, r["y"])
    np.testing.assert_array_equal(r.outputs[2:].T, r["z"])
    assert r.state_labels == ["ramp/x[0]", "ramp/x[1]"] and r.states.shape == (2, r.time.size)
    np.testing.assert_allclose(r.states[:, -1], [2.0, 2.0], atol=1e-9)
    assert "ramp/double.y" in r.signal_names and set(r.names) == set(r.signal_names) | {"y", "z"}


def test_to_pandas_round_trips_through_csv_and_matches_the_arrays(tmp_path):
    r = simulate(ramp(2), 1.0)
    frame = r.to_pandas()
    assert list(frame.columns[:5]) == ["time", "y[0]", "y[1]", "z[0]", "z[1]"]
    np.testing.assert_array_equal(frame["time"].to_numpy(), r.time)
    np.testing.assert_array_equal(frame[["z[0]", "z[1]"]].to_numpy(), r["z"])
    back = pd.read_csv(r.to_csv(tmp_path / "r.csv"))
    assert list(back.columns) == list(frame.columns)
    np.testing.assert_allclose(back.to_numpy(), frame.to_numpy(), rtol=1e-15, atol=0)
    with_states = r.to_pandas(["y"], states=True)
    assert list(with_states.columns) == ["time", "y[0]", "y[1]", "ramp/x[0]", "ramp/x[1]"]
    np.testing.assert_array_equal(with_states["ramp/x[1]"].to_numpy(), r.states[1])


def test_sample_without_a_name_samples_every_signal():
    r = simulate(ramp(), 1.0)
    times = np.linspace(0.0, 1.0, 11)
    every = r.sample(times)
    assert list(every) == r.output_names + r.signal_names
    for name, values in every.items():
        np.testing.assert_array_equal(values, r.sample(name, times))
    np.testing.assert_allclose(every["ramp/x.y"][:, 0], 2 * times, atol=1e-9)
    np.testing.assert_allclose(every["y"][:, 0], 2 * times, atol=1e-9)  # held, right-continuous at the hits
    np.testing.assert_allclose(every["z"][:, 0], 4 * times, atol=1e-9)


def test_sampling_outside_the_run_is_refused_not_extrapolated():
    r = simulate(ramp(), 1.0)
    with pytest.raises(ParameterError, match=r"(?s)outside the run.*times in \[0, 1\] s.*e\.g\. 5 s"):
        r.sample("y", 5.0)
    with pytest.raises(ParameterError, match="outside the run"):
        r.sample([-0.1, 0.5])
    with pytest.raises(ParameterError, match="needs the times"):
        r.sample("y")


def test_unknown_name_lists_the_outputs_and_the_nearest_block_outputs():
    r = simulate(ramp(), 1.0)
    with pytest.raises(UnknownPortError, match=r"(?s)no signal of this name.*'sampler.z'.*outputs: y, z"
                                               r".*nearest block outputs: sampler\.y") as info:
        r["sampler.z"]
    assert isinstance(info.value, KeyError)
    with pytest.raises(UnknownPortError, match=r"(?s)'nope'.*outputs: y, z.*block outputs: \S"):
        r["nope"]
    with pytest.raises(UnknownPortError, match=r"nearest block outputs: .*\bx\.y"):
        r.sample("ramp/x.yy", [0.5])


def test_events_list_the_sample_instants_and_the_blocks_events_in_order():
    from blockrc import Step

    b = DiagramBuilder("stepped")
    step = b.add(Step("step", step_time_s=0.25, initial=0.0, final=1.0))
    sampler = b.add(ZeroOrderHold("sampler", 0.1))
    b.connect(step.output("y"), sampler.input("u"))
    b.export_output(sampler.output("y"), "y")
    d = b.build()
    r = simulate(d, 0.5)
    np.testing.assert_allclose(r.sample_instants, np.arange(6) * 0.1, rtol=0, atol=1e-15)
    kinds = [(e.kind, round(float(e), 12)) for e in r.events]
    assert kinds == [("sample", 0.0), ("sample", 0.1), ("sample", 0.2), ("time", 0.25), ("sample", 0.3),
                     ("sample", 0.4), ("sample", 0.5)]
    (timed,) = [e for e in r.events if e.kind == "time"]
    assert timed.block == "stepped/step" and timed.name
    again = simulate(d, 0.5)
    again.events = list(r.events)  # set (as a whole run does): the same list
    assert [(e.kind, round(float(e), 12)) for e in again.events] == kinds


def test_a_whole_run_lists_its_sample_instants_as_events_too():
    d = ramp()
    r, whole = simulate(d, 0.5), simulate(d, 0.5, whole_run=True, step_s=0.05)
    np.testing.assert_array_equal(whole.sample_instants, r.sample_instants)
    assert [e.kind for e in whole.events] == ["sample"] * 6
