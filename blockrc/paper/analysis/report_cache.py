"""The paper part of the stability report, cached on disk.

The paper's analysis (condition (13) table, the divergence runs, the lifted maps
of several seeds) takes about a minute and depends only on the case, the seeds,
``gamma`` and blockrc's code. It is stored as a pickle in the blockrc cache
(``$BLOCKRC_CACHE_DIR`` or ``~/.cache/blockrc``, folder ``report``) under a
SHA-256 of those inputs: the source of every blockrc module and the versions of
the numerical libraries, so a changed blockrc or library recomputes it.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import pickle
from importlib import metadata
from pathlib import Path
from typing import Any, Callable, Optional, Sequence, TypeVar

import numpy as np

from ...simulation.codegen import cache_dir

T = TypeVar("T")

#: Libraries whose version enters the key.
LIBRARIES = ("numpy", "scipy", "casadi", "control", "matplotlib")


def _plain(value: Any) -> Any:
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    return value


def code_digest() -> str:
    """SHA-256 of every blockrc source file (path and content) and the libraries' versions."""
    root = Path(__file__).resolve().parents[1]
    h = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        h.update(str(path.relative_to(root)).encode())
        h.update(path.read_bytes())
    for name in LIBRARIES:
        try:
            h.update(f"{name}={metadata.version(name)}".encode())
        except metadata.PackageNotFoundError:
            h.update(f"{name}=missing".encode())
    return h.hexdigest()


def cache_key(case: Any, seeds: Sequence[int], gamma: float) -> str:
    """The key of the paper analysis of ``case`` for these seeds and ``gamma``."""
    inputs = json.dumps({"case": _plain(case), "seeds": list(seeds), "gamma": float(gamma)}, sort_keys=True)
    return hashlib.sha256((inputs + code_digest()).encode()).hexdigest()[:24]


def cached(key: str, compute: Callable[[], T], use_cache: bool = True) -> tuple[T, Optional[Path]]:
    """``compute()``'s result, from the cache file of ``key`` if there is one.

    Returns the value and the cache file (``None`` when the cache is not used).
    An unreadable cache file is recomputed and rewritten.
    """
    if not use_cache:
        return compute(), None
    path = cache_dir() / "report" / f"paper_analysis_{key}.pickle"
    if path.is_file():
        try:
            with path.open("rb") as fh:
                return pickle.load(fh), path
        except (OSError, pickle.UnpicklingError, EOFError, AttributeError, ImportError):
            pass
    value = compute()
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    with tmp.open("wb") as fh:
        pickle.dump(value, fh, protocol=pickle.HIGHEST_PROTOCOL)
    tmp.replace(path)
    return value, path
