"""Whole-run functions on disk: found by the hash of what they are built from.

The key of a run hashes everything its function depends on: the fused
functions of the diagram (CasADi's serialisation of the signal map, the state
derivative and the event function of every set of rates that hit together),
the run's plan (every event, interval and history read,
:mod:`~blockrc.simulation.run_plan`), the initial history, the options that
shape the function (nodes, step, record, C flags) and the versions of CasADi
and of this format. Computing it needs no tracing and no C: a later process, or
a Dask worker, with the same diagram finds the compiled library (``jit=True``)
or the serialised function (``jit=False``) and its metadata in the cache folder
(:mod:`~blockrc.simulation.cache`) and loads them.

An entry is ``blockrc_run_<key>.npz`` (recorded times, piece sizes, sample
instants) plus ``blockrc_run_<key>.so`` or ``blockrc_run_<key>.casadi``.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any, Optional, Sequence

import casadi as ca
import numpy as np

from ..framework.layout import Layout
from . import cache
from .evaluation import FusedSystem
from .run_plan import RunPlan

#: Changes whenever the layout of the whole-run function changes.
FORMAT_VERSION = "blockrc-run-3"
#: The modules whose code shapes a whole-run function; their source is part of every key,
#: so a changed blockrc never loads a function built by another version.
BUILDER_MODULES = ("run_builder.py", "run_plan.py", "run_cache.py", "unrolled.py", "block_functions.py")
#: Name of the run function inside its library.
FUNCTION_NAME = "blockrc_run"


@dataclass(frozen=True)
class RunArtefacts:
    """A whole-run function with what the result needs to unpack its outputs."""

    function: ca.Function
    times: np.ndarray
    piece_sizes: tuple[int, ...]
    events: tuple[float, ...]


def run_key(
    fused: FusedSystem, layout: Layout, plan: RunPlan, shape: dict[str, Any], record: Optional[Sequence[int]],
) -> str:
    """The content hash of a run (see the module docstring); 32 hex digits."""
    h = hashlib.sha256()
    hitting = sorted({tuple(sorted(u.hitting)) for u in plan.units if u.hitting is not None})
    for fn in [fused.signals_fn, fused.ode_fn] + [fused.event_fn(frozenset(hs)) for hs in hitting]:
        h.update(fn.serialize().encode())
        h.update(b"\0")
    delays = []
    flat = fused.flat
    for slot in layout.delays:
        sid = flat.leaves[slot.leaf].input_signals[slot.spec.port_index]
        delays.append([slot.leaf, slot.k, slot.width, slot.spec.delay_s, layout.signal[sid].start])
    head = {
        "format": FORMAT_VERSION, "casadi": ca.__version__, "code": _code_digest(), "shape": shape,
        "record": None if record is None else list(record), "delays": delays,
        "sizes": [layout.nx, layout.n_xd, layout.n_held, layout.n_params, layout.n_external, layout.n_signals],
        "hitting": hitting,
    }
    h.update(json.dumps(head, sort_keys=True, default=str).encode())
    h.update(repr(plan.describe()).encode())
    for pieces in plan.initial_pieces:
        for coefs in pieces:
            h.update(np.ascontiguousarray(coefs, dtype=float).tobytes())
    return h.hexdigest()[:32]


@lru_cache(maxsize=None)
def _code_digest() -> str:
    here = Path(__file__).resolve().parent
    h = hashlib.sha256()
    for name in BUILDER_MODULES:
        h.update((here / name).read_bytes())
    return h.hexdigest()[:16]


def _names(key: str) -> tuple[str, str, str]:
    stem = f"{cache.PREFIX}run_{key}"
    return f"{stem}.npz", f"{stem}.so", f"{stem}.casadi"


def load(key: str, jit: bool) -> Optional[RunArtefacts]:
    """The run stored under ``key`` (compiled when ``jit``), or None if it is not (fully) in the cache."""
    meta_name, lib_name, fn_name = _names(key)
    meta = cache.lookup(meta_name)
    body = cache.lookup(lib_name if jit else fn_name)
    if meta is None or body is None:
        return None
    try:
        with np.load(meta, allow_pickle=False) as data:
            times, sizes, events = data["times"], data["piece_sizes"], data["events"]
        if jit:
            function = ca.external(FUNCTION_NAME, str(body))
        else:
            function = ca.Function.deserialize(body.read_text())
    except (OSError, ValueError, KeyError, RuntimeError):  # removed or damaged meanwhile: make it again
        return None
    cache.count("hit")
    return RunArtefacts(function, times, tuple(int(s) for s in sizes), tuple(float(e) for e in events))


def save(key: str, function: ca.Function, times: np.ndarray, piece_sizes: Sequence[int], events: Sequence[float],
         library: Optional[Path]) -> None:
    """Store a run: the compiled ``library`` (already in the cache) or the serialised function, then the metadata."""
    import io

    meta_name, _, fn_name = _names(key)
    if library is None:
        cache.store(fn_name, function.serialize().encode())
    buffer = io.BytesIO()
    np.savez(buffer, times=np.asarray(times, float), piece_sizes=np.asarray(piece_sizes, np.int64),
             events=np.asarray(events, float))
    cache.store(meta_name, buffer.getvalue())


def library_name(key: str) -> str:
    """The cache file name of the compiled run ``key``."""
    return _names(key)[1]
