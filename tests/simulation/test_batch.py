"""simulate_batch: runs in lock-step give the single-run results, number for number."""

import numpy as np
import pytest

from blockrc import simulate
from blockrc.errors import SimulationError
from blockrc.simulation import simulate_batch

from test_paths import sampled_pendulum


def test_batched_runs_equal_single_runs():
    d = sampled_pendulum()
    contexts = []
    for g in (9.81, 5.0, 20.0):
        ctx = d.create_context()
        ctx.set_parameter("loop/pend", "g_over_l", g)
        contexts.append(ctx)
    batch = simulate_batch(d, 2.0, contexts)
    for ctx, got in zip(contexts, batch):
        alone = simulate(d, 2.0, context=ctx)
        assert np.array_equal(got.time, alone.time)
        assert np.max(np.abs(got["pend.theta"] - alone["pend.theta"])) <= 1e-12
        assert np.max(np.abs(got["delay.y"] - alone["delay.y"])) <= 1e-12
    assert np.max(np.abs(batch[0]["pend.theta"] - batch[1]["pend.theta"])) > 1e-3  # the runs differ


def test_batch_needs_the_compiled_path():
    d = sampled_pendulum(symbolic=False)
    with pytest.raises(SimulationError, match="compiled path needs every continuous block to be symbolic"):
        simulate_batch(d, 1.0, [d.create_context()])
