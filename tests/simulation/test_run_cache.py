"""Compile once, everywhere: whole-run functions found on disk by content, in any later process."""

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from blockrc import DiagramBuilder, Gain, Integrator, Sine, SimulationOptions, TransportDelay, simulate
from blockrc.errors import DiagramError, ParameterError
from blockrc.simulation import cache
from blockrc.simulation.codegen import generate_source
from blockrc.simulation.recording import recorded_signals
from blockrc.simulation.run_builder import RunBuilder
from blockrc.simulation.unrolled import _Tracer

from test_paths import sampled_pendulum

REPO = Path(__file__).resolve().parents[2]
RK4 = dict(whole_run=True, step_s=2e-3)

#: A script run in fresh processes: one rk4 + jit run of a delayed loop, then the cache counters.
SCRIPT = textwrap.dedent("""
    import json, sys
    import numpy as np
    from blockrc import DiagramBuilder, Gain, Integrator, Sine, TransportDelay, simulate
    from blockrc.simulation import cache

    b = DiagramBuilder("delayed_loop")
    src = b.add(Sine("src", 1.0, 0.5))
    lag = b.add(Integrator("lag"))
    dly = b.add(TransportDelay("dly", 0.25))
    k = b.add(Gain("k", -1.5))
    b.connect(src.output("y"), dly.input("u"))
    b.connect(dly.output("y"), k.input("u"))
    b.connect(k.output("y"), lag.input("u"))
    b.export_output(lag.output("y"), "y")
    r = simulate(b.build(), 3.0, whole_run=True, step_s=1e-3, jit=True, record=["y"])
    print(json.dumps({"counters": cache.counters(), "y": r["y"][:, 0].tolist()}))
""")


def delayed_loop():
    b = DiagramBuilder("delayed_loop")
    src = b.add(Sine("src", 1.0, 0.5))
    lag = b.add(Integrator("lag"))
    dly = b.add(TransportDelay("dly", 0.25))
    k = b.add(Gain("k", -1.5))
    b.connect(src.output("y"), dly.input("u"))
    b.connect(dly.output("y"), k.input("u"))
    b.connect(k.output("y"), lag.input("u"))
    b.export_output(lag.output("y"), "y")
    return b.build()


def run_script(cache_dir, script):
    env = {"BLOCKRC_CACHE_DIR": str(cache_dir), "PYTHONPATH": str(REPO), "PATH": "/usr/bin:/bin"}
    return subprocess.Popen([sys.executable, "-c", script], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)


def result_of(proc):
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    return json.loads(out.strip().splitlines()[-1])


def test_a_second_process_does_no_tracing_and_no_gcc_call(tmp_path):
    first = result_of(run_script(tmp_path, SCRIPT))
    assert first["counters"]["trace"] == 1 and first["counters"]["compile"] == 1
    second = result_of(run_script(tmp_path, SCRIPT))
    assert second["counters"]["trace"] == 0 and second["counters"]["compile"] == 0
    assert second["counters"]["hit"] >= 1
    assert second["y"] == first["y"]  # the same library, the same numbers


def test_processes_starting_together_build_a_run_once_per_machine(tmp_path):
    procs = [run_script(tmp_path, SCRIPT) for _ in range(3)]
    counts = [result_of(p)["counters"] for p in procs]
    assert sum(c["trace"] for c in counts) == 1 and sum(c["compile"] for c in counts) == 1


@pytest.fixture()
def cache_dir(tmp_path, monkeypatch):
    monkeypatch.setenv("BLOCKRC_CACHE_DIR", str(tmp_path))
    return tmp_path


def test_delayed_loop_on_the_whole_run_path_equals_cvodes(cache_dir):
    d = delayed_loop()
    ref = simulate(d, 3.0, rtol=1e-12, atol=1e-12)
    for jit in (False, True):
        r = simulate(d, 3.0, jit=jit, **RK4)
        assert np.array_equal(r.time, ref.time)
        assert np.max(np.abs(r["y"] - ref["y"])) < 1e-9
        assert np.max(np.abs(r["dly.y"] - ref["dly.y"])) < 1e-9


def test_the_vm_path_is_cached_too(cache_dir):
    before = cache.counters()
    simulate(delayed_loop(), 1.0, **RK4)
    simulate(delayed_loop(), 1.0, **RK4)  # an equal diagram: found in this process, no second build
    after = cache.counters()
    assert after["trace"] - before["trace"] == 1 and after["compile"] == before["compile"]
    assert any(p.suffix == ".casadi" for p in cache_dir.iterdir())


def test_periodic_runs_make_one_function_per_kind_of_interval(cache_dir):
    d = sampled_pendulum()
    sizes = []
    for stop in (2.0, 20.0):  # 40 and 400 sample instants
        tracer = _Tracer(d, SimulationOptions(**RK4))
        tracer.trace(stop)
        stretches = tracer.plan.stretches()
        assert len(stretches) <= 3 and max(len(s) for s in stretches) >= 0.9 * len(tracer.plan.units)
        fn = RunBuilder(tracer.engine.fused, tracer.layout, tracer.plan, 2e-3, None).build()
        sizes.append(len(generate_source([fn], "blockrc_run_size")))
    assert sizes[1] < 1.6 * sizes[0]  # ten times the run, not ten times the C (the start times are data)


def test_record_keeps_only_the_signals_asked_for(cache_dir):
    d = delayed_loop()
    everything = simulate(d, 2.0, **RK4)
    some = simulate(d, 2.0, record=("y", "dly.y"), **RK4)
    assert np.array_equal(some["y"], everything["y"]) and np.array_equal(some["dly.y"], everything["dly.y"])
    assert np.array_equal(some.sample("y", [0.3, 1.7]), everything.sample("y", [0.3, 1.7]))
    assert set(some.names) == {"delayed_loop/lag.y", "delayed_loop/dly.y", "y"}
    with pytest.raises(DiagramError, match=r"(?s)was not recorded.*signal: k\.y.*record="):
        some["k.y"]
    with pytest.raises(DiagramError, match=r"(?s)record names an unknown signal.*nope\.y"):
        simulate(d, 2.0, record=("nope.y",), **RK4)
    with pytest.raises(ParameterError, match="record must name the signals"):
        SimulationOptions(record=[1, 2])
    cvodes = simulate(d, 2.0, record=("y",))  # the other paths keep the same signals
    assert set(cvodes.names) == {"delayed_loop/lag.y", "y"} and list(cvodes.to_numpy()[1]) == ["y", "delayed_loop/lag.y"]
    with pytest.raises(DiagramError, match="was not recorded"):
        cvodes.sample("k.y", 1.0)


def test_cache_size_cap_evicts_least_recently_used_entries(cache_dir, monkeypatch):
    payload = b"x" * 400_000
    for i in range(3):
        cache.store(f"blockrc_test_{i:016x}.bin", payload)
    assert cache.lookup(f"blockrc_test_{0:016x}.bin") is not None  # used again: now the newest
    monkeypatch.setenv("BLOCKRC_CACHE_MAX_MB", "1")
    cache.store(f"blockrc_test_{3:016x}.bin", payload)  # 1.6 MB > 1 MB: the two least recently used go
    kept = sorted(p.name for p in cache_dir.iterdir() if p.suffix == ".bin")
    assert kept == [f"blockrc_test_{0:016x}.bin", f"blockrc_test_{3:016x}.bin"]
    assert cache.info().size_bytes == 800_000
    monkeypatch.setenv("BLOCKRC_CACHE_MAX_MB", "-3")
    with pytest.raises(ParameterError, match="BLOCKRC_CACHE_MAX_MB"):
        cache.max_bytes()


def test_blockrc_cache_info_and_clear(cache_dir, capsys):
    from blockrc.cli.main import main

    simulate(delayed_loop(), 1.0, jit=True, **RK4)
    (cache_dir / "notes.txt").write_text("not ours")
    assert main(["cache", "info"]) == 0
    out = capsys.readouterr().out
    assert str(cache_dir) in out and "1 whole-run functions" in out
    assert main(["cache", "clear"]) == 0
    assert "removed" in capsys.readouterr().out
    assert [p.name for p in cache_dir.iterdir() if p.is_file()] == ["notes.txt"]


def test_cache_folder_follows_xdg_cache_home(tmp_path, monkeypatch):
    monkeypatch.delenv("BLOCKRC_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    if sys.platform.startswith("linux"):
        assert cache.cache_dir() == tmp_path / "xdg" / "blockrc"
    monkeypatch.setenv("BLOCKRC_CACHE_DIR", str(tmp_path / "mine"))
    assert cache.cache_dir() == tmp_path / "mine"


def test_recorded_signals_resolve_exported_outputs_and_block_outputs():
    d = delayed_loop()
    ids = recorded_signals(d.flat, ["y", "dly.y"])
    assert [d.flat.signals[i].name for i in ids] == ["delayed_loop/lag.y", "delayed_loop/dly.y"] or \
        sorted(d.flat.signals[i].name for i in ids) == ["delayed_loop/dly.y", "delayed_loop/lag.y"]
    assert recorded_signals(d.flat, None) is None
