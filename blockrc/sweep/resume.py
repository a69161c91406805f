"""Resuming a sweep: which cells are still to run, grouped by shared diagram.

A sweep resumes from its results store: every cell whose key has a ``done``
row is skipped, every other cell (never run, or failed) is run. The store
remembers the target it belongs to, and a resumed sweep must have the same one,
so results of different models or cases never mix in one file.
"""

from __future__ import annotations

import json
from collections import OrderedDict
from typing import Hashable, Iterable, Iterator

from .cells import Cell, cell_key
from .store import ResultStore, StoreError
from .target import SweepTarget


def open_for(store: ResultStore, target: SweepTarget, resume: bool) -> set[str]:
    """Check that ``store`` may take ``target``'s results and return the keys already done.

    Parameters
    ----------
    store : ResultStore
        The store.
    target : SweepTarget
        What the sweep computes.
    resume : bool
        Whether results already in the store may be kept (and their cells skipped).

    Raises
    ------
    StoreError
        The store holds results of another target, or holds results and
        ``resume`` is false.
    """
    description = json.loads(json.dumps(target.describe(), sort_keys=True))  # as stored: tuples become lists
    existing = store.get_target()
    rows = store.count()
    if existing is not None and existing != description:
        raise StoreError(
            "the results store holds the results of a different sweep target",
            found=str(store.path), expected=_short(description),
            hint=f"the store's target is {_short(existing)} and differs in {_differences(existing, description)}; "
            "use another --store",
        )
    if rows and not resume:
        raise StoreError(
            f"the results store already holds {rows} results", found=str(store.path),
            hint="pass --resume (resume=True) to continue that sweep, or give a new --store",
        )
    if existing is None:
        store.set_target(description)
    return store.done_keys()


def _short(description: dict) -> str:
    kind = description.get("kind")
    return f"{kind} {description.get('path', '')}".strip()


def _differences(a: dict, b: dict, prefix: str = "") -> str:
    """The names of the (nested) fields in which two descriptions differ, comma-separated."""
    names = []
    for key in sorted(set(a) | set(b)):
        x, y = a.get(key), b.get(key)
        if isinstance(x, dict) and isinstance(y, dict):
            inner = _differences(x, y, f"{prefix}{key}.")
            names += [inner] if inner else []
        elif x != y:
            names.append(f"{prefix}{key}")
    return ", ".join(names)


def pending_cells(cells: Iterable[Cell], done: set[str]) -> Iterator[Cell]:
    """The cells whose keys are not in ``done``, in order, each once (a repeated cell is dropped)."""
    seen: set[str] = set()
    for cell in cells:
        key = cell_key(cell)
        if key not in done and key not in seen:
            seen.add(key)
            yield cell


def grouped(
    cells: Iterable[Cell], target: SweepTarget, batch_size: int, max_open: int = 64,
) -> Iterator[tuple[Hashable, list[Cell]]]:
    """Groups of at most ``batch_size`` cells that share a structure key.

    A group is emitted as soon as it is full, or when more than ``max_open``
    groups are open (the oldest goes first); the rest at the end. At most
    ``max_open * batch_size`` cells are held back, so memory does not grow with
    the number of cells.
    """
    open_groups: "OrderedDict[Hashable, list[Cell]]" = OrderedDict()
    for cell in cells:
        structure = target.structure_key(cell)
        group = open_groups.setdefault(structure, [])
        group.append(cell)
        if len(group) >= batch_size:
            yield structure, open_groups.pop(structure)
        elif len(open_groups) > max_open:
            yield open_groups.popitem(last=False)
    while open_groups:
        yield open_groups.popitem(last=False)
