"""Generated C (jit=True): same numbers as CasADi's virtual machine, compiled once."""

import numpy as np
import pytest

from blockrc import simulate
from blockrc.errors import SimulationError
from blockrc.simulation import codegen

from test_paths import sampled_pendulum


@pytest.fixture()
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("BLOCKRC_CACHE_DIR", str(tmp_path))
    return tmp_path


def test_compiled_c_equals_the_virtual_machine_and_is_cached(cache):
    d = sampled_pendulum()
    vm = simulate(d, 2.0, rtol=1e-10, atol=1e-12)
    c = simulate(d, 2.0, rtol=1e-10, atol=1e-12, jit=True)
    assert np.max(np.abs(c["pend.theta"] - vm["pend.theta"])) < 1e-12
    libraries = sorted(p.name for p in cache.glob("*.so"))
    assert len(libraries) == 2  # continuous part, and the one event pattern
    stamps = {p: p.stat().st_mtime_ns for p in cache.glob("*.so")}
    again = simulate(sampled_pendulum(), 2.0, rtol=1e-10, atol=1e-12, jit=True)  # a new, equal diagram
    assert {p: p.stat().st_mtime_ns for p in cache.glob("*.so")} == stamps
    assert np.array_equal(again["pend.theta"], c["pend.theta"])


def test_missing_compiler_is_a_clear_error(cache, monkeypatch):
    monkeypatch.setenv("CC", "")
    monkeypatch.setattr(codegen.shutil, "which", lambda name: None)
    with pytest.raises(SimulationError, match=r"(?s)needs a C compiler.*gcc"):
        simulate(sampled_pendulum(), 0.5, jit=True)
