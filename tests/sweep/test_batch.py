"""Batched runs (one simulate_batch call per group) agree with single runs to 1e-12."""

import numpy as np
import pytest

from blockrc.paper import PaperCase
from blockrc.paper import PaperTarget
from blockrc.sweep import ModelFileTarget
from blockrc.sweep import batch as sweep_batch
from blockrc.sweep.batch import simulate_contexts


def _spy_on_batch(monkeypatch):
    """Count the calls of the real simulate_batch (it still does the work)."""
    real = sweep_batch.simulation.simulate_batch
    calls = []

    def counting(*args, **kwargs):
        calls.append(len(args[2]))
        return real(*args, **kwargs)

    monkeypatch.setattr(sweep_batch.simulation, "simulate_batch", counting)
    return calls


def _compare(results_batch, results_single, names):
    for rb, rs in zip(results_batch, results_single):
        np.testing.assert_allclose(rb.time, rs.time, rtol=0, atol=1e-12)
        for name in names:
            np.testing.assert_allclose(rb[name], rs[name], rtol=0, atol=1e-12)


def test_paper_group_batched_equals_single(monkeypatch):
    calls = _spy_on_batch(monkeypatch)
    target = PaperTarget(PaperCase.from_file().with_(cycles=2))
    prepared = target.prepare(("rc", 0.25))
    cells = [{"scheme": "rc", "T": 0.25, "gamma": g, "seed": s} for g, s in ((0.0, 0), (0.25, 2), (0.5, 3))]
    stop = target.stop_time(prepared)
    contexts = [target.context_for(prepared, c) for c in cells]
    batched = simulate_contexts(prepared.diagram, stop, contexts, target.options, use_batch=True)
    assert calls == [3]
    single = simulate_contexts(prepared.diagram, stop, contexts, target.options, use_batch=False)
    assert calls == [3]
    _compare(batched, single, ["q", "q_ref", "tau"])
    for cell, rb, rs in zip(cells, batched, single):
        mb, ms = target.measure(prepared, cell, rb), target.measure(prepared, cell, rs)
        assert abs(mb["max_error"] - ms["max_error"]) <= 1e-12
        assert abs(mb["via_error"] - ms["via_error"]) <= 1e-12
    assert len({float(r["q"][-1, 0]) for r in batched}) == 3  # the contexts really differ


def test_model_group_batched_equals_single_and_analytic(monkeypatch, cheap_model):
    calls = _spy_on_batch(monkeypatch)
    target = ModelFileTarget(cheap_model, ["final:y", "max_abs:gain.y"])
    cells = [{"tau_s": 0.25, "gain.K": k} for k in (0.5, 1.0, 2.0, 4.0)]
    batched = target.run_group((("tau_s", 0.25),), cells, use_batch=True)
    assert calls == [4]
    single = target.run_group((("tau_s", 0.25),), cells, use_batch=False)
    assert calls == [4]
    for cell, b, s in zip(cells, batched, single):
        assert b.ok and s.ok
        assert abs(b.metrics["final:y"] - s.metrics["final:y"]) <= 1e-12
        assert b.metrics["max_abs:gain.y"] == s.metrics["max_abs:gain.y"] == cell["gain.K"]
        assert b.metrics["final:y"] == pytest.approx(cell["gain.K"] * (1 - np.exp(-1.0 / 0.25)), rel=1e-6)


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")
def test_a_failing_cell_fails_alone_in_its_batch(cheap_model):
    # rate.K = 1 / tau: a huge negative rate makes y overflow in that cell only
    target = ModelFileTarget(cheap_model, ["final:y"])
    cells = [{"rate.K": 2.0}, {"rate.K": -2000.0}, {"rate.K": 4.0}]
    good, bad, other = target.run_group((), cells, use_batch=True)
    assert bad.metrics is None and "not finite" in bad.error
    assert good.error is None and good.metrics["final:y"] == pytest.approx(1 - np.exp(-2.0), rel=1e-6)
    assert other.error is None and other.metrics["final:y"] == pytest.approx(1 - np.exp(-4.0), rel=1e-6)
