"""Loaded FMU libraries are kept for the next run's instance, and unloaded with their archive."""

from __future__ import annotations

import gc

import numpy as np

from blockrc import Constant, DiagramBuilder, Simulator, simulate
from blockrc.fmi.importing import fmu_block, idle_libraries, live_instances
from blockrc.fmi.importing.instance import MAX_IDLE_LIBRARIES


def lag_loop(path, kind="cs"):
    b = DiagramBuilder("loop")
    c = b.add(Constant("c", [1.0, 1.0]))
    p = b.add(fmu_block("plant", path, kind, **({"communication_period_s": 0.01} if kind == "cs" else {})))
    b.connect(c.output("y"), p.input("u"))
    b.export_output(p.output("y"), "y")
    return b.build()


def exact(t):
    return 1 - np.exp(-np.asarray(t)[:, None] / np.array([0.5, 2.0]))


def test_consecutive_runs_reuse_the_loaded_library_and_give_the_same_numbers(fmus):
    gc.collect()
    before = idle_libraries()
    d = lag_loop(fmus["lag_fmi2"])
    first = simulate(d, 1.0)
    kept = idle_libraries()
    assert kept > before  # the freed instances left their library loaded
    runs = [simulate(d, 1.0) for _ in range(3 * MAX_IDLE_LIBRARIES)]
    assert idle_libraries() == kept  # reused, not piled up
    t = np.linspace(0.0, 1.0, 11)
    for r in runs:
        np.testing.assert_array_equal(r.sample("y", t), first.sample("y", t))
    assert live_instances() == 0


def test_two_runs_at_once_get_instances_of_their_own(fmus):
    d = lag_loop(fmus["lag_fmi3"], "me")
    one, two = Simulator(d), Simulator(d)
    one.advance_to(0.5)
    two.advance_to(1.0)  # while the first run's instance is open
    one.advance_to(1.0)
    t = np.linspace(0.0, 1.0, 11)
    for sim in (one, two):
        assert np.max(np.abs(sim.result.sample("y", t) - exact(t))) < 1e-5
    one.close(), two.close()
    assert live_instances() == 0


def test_the_libraries_of_a_freed_archive_are_unloaded(fmus):
    gc.collect()
    before = idle_libraries()
    d = lag_loop(fmus["lag_fmi2"], "me")
    simulate(d, 0.1)
    assert idle_libraries() > before
    del d
    gc.collect()
    assert idle_libraries() == before
