"""Resuming: which cells are pending, the target check, bounded grouping."""

import pytest

from blockrc.sweep import ModelFileTarget, ParameterGrid, ResultStore, StoreError, cell_key
from blockrc.sweep.resume import grouped, open_for, pending_cells
from blockrc.sweep.store import CellOutcome


def test_open_for_checks_the_target_and_the_resume_flag(tmp_path, cheap_model):
    target = ModelFileTarget(cheap_model)
    other = ModelFileTarget(cheap_model, stop_time_s=2.0)
    with ResultStore(tmp_path / "s.sqlite") as store:
        assert open_for(store, target, resume=False) == set()
        store.write([CellOutcome(cell_key({"gain.K": 1}), {"gain.K": 1}, {"final:y": 0.8}, None, 0.0, "w")])
        with pytest.raises(StoreError, match="already holds 1 results") as info:
            open_for(store, target, resume=False)
        assert "--resume" in info.value.context["hint"]
        assert open_for(store, target, resume=True) == {cell_key({"gain.K": 1})}
        with pytest.raises(StoreError, match="different sweep target"):
            open_for(store, other, resume=True)


def test_pending_cells_skip_done_keys():
    grid = ParameterGrid({"k": [1, 2, 3, 4]})
    done = {cell_key({"k": 2}), cell_key({"k": 4})}
    assert list(pending_cells(grid, done)) == [{"k": 1}, {"k": 3}]


def test_grouping_is_by_structure_and_bounded(cheap_model):
    target = ModelFileTarget(cheap_model)
    grid = ParameterGrid({"tau_s": [0.1, 0.2, 0.3], "gain.K": [1, 2, 3, 4, 5]})
    groups = list(grouped(grid, target, batch_size=2))
    assert sum(len(g) for _, g in groups) == 15
    for structure, cells in groups:
        assert len(cells) <= 2
        assert {target.structure_key(c) for c in cells} == {structure}
    # interleaved structures with a small open-group limit: never more than max_open groups held back
    interleaved = ParameterGrid({"gain.K": [1, 2, 3, 4], "tau_s": [0.1 * i for i in range(1, 11)]})
    seen, held = 0, []
    def counting():
        nonlocal seen
        for cell in interleaved:
            seen += 1
            yield cell
    emitted = 0
    for _, cells in grouped(counting(), target, batch_size=4, max_open=3):
        emitted += len(cells)
        held.append(seen - emitted)
    assert emitted == 40 and max(held) <= 3 * 3
