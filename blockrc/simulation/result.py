"""Simulation results: named signals over time, dense output, CSV and plots."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any, Iterable, Optional, Sequence, Union

import numpy as np

from ..errors import DiagramError
from ..framework.flat import FlatSystem
from ..framework.layout import Layout
from .history import evaluate, fit


class SimulationResult:
    """Time, signals and states of one run.

    Samples are taken at the Chebyshev-Lobatto nodes of every integration interval
    (so an event instant appears twice: the value just before and just after it).
    :meth:`sample` evaluates any signal at any time from the per-interval
    polynomials (dense output, right-continuous at events).

    Examples
    --------
    >>> r = simulate(diagram, 1.0)                       # doctest: +SKIP
    >>> r.time, r["plant.y"]                             # doctest: +SKIP
    >>> r.sample("plant.y", np.linspace(0, 1, 101))      # doctest: +SKIP
    """

    def __init__(self, flat: FlatSystem, layout: Layout) -> None:
        self.flat = flat
        self.layout = layout
        self._t: list[np.ndarray] = []
        self._x: list[np.ndarray] = []
        self._s: list[np.ndarray] = []
        self._cache: Optional[tuple[np.ndarray, np.ndarray, np.ndarray]] = None
        self.events: list[float] = []
        self.engine = ""
        #: Ids of the recorded signals (``SimulationOptions.record``); None: every signal.
        self.recorded: Optional[tuple[int, ...]] = None
        self._columns: list[slice] = layout.signal  # where each signal is in the appended arrays
        self._width = layout.n_signals

    # ------------------------------------------------------------ recording
    def compact(self, recorded: tuple[int, ...]) -> None:
        """Keep only the signals ``recorded``: appended arrays hold just their columns, in id order."""
        self.recorded = tuple(recorded)
        columns = list(self.layout.signal)
        off = 0
        for sid in self.recorded:
            width = self.layout.signal[sid].stop - self.layout.signal[sid].start
            columns[sid] = slice(off, off + width)
            off += width
        self._columns, self._width = columns, off
        self._cache = None

    def append(self, times: np.ndarray, xc: np.ndarray, signals: np.ndarray) -> None:
        self._t.append(times)
        self._x.append(xc)
        self._s.append(signals)
        self._cache = None

    def drop_last(self) -> None:
        """Remove the last recorded segment."""
        for seq in (self._t, self._x, self._s):
            seq.pop()
        self._cache = None

    def _arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if self._cache is None:
            if self._t:
                self._cache = (np.concatenate(self._t), np.concatenate(self._x), np.concatenate(self._s))
            else:
                self._cache = (np.zeros(0), np.zeros((0, self.layout.nx)), np.zeros((0, self._width)))
        return self._cache

    # ------------------------------------------------------------ access
    @property
    def time(self) -> np.ndarray:
        """Sample times [s], nondecreasing."""
        return self._arrays()[0]

    @property
    def names(self) -> list[str]:
        """Names of all (recorded) signals (``path.port``) and exported outputs."""
        kept = self._kept()
        return [s.name for s in kept] + [n for n, sid in self.flat.outputs.items() if self._is_recorded(sid)]

    def _kept(self) -> list[Any]:
        return [s for s in self.flat.signals if self._is_recorded(s.id)]

    def _is_recorded(self, sid: int) -> bool:
        return self.recorded is None or sid in self.recorded

    def _signal_id(self, name: str) -> int:
        sid = self.flat.signal(name).id
        if not self._is_recorded(sid):
            raise DiagramError(
                "the signal was not recorded", signal=name,
                found="recorded: " + ", ".join(s.name for s in self._kept()),
                hint="simulate with record=None (every signal) or add the signal to record=",
            )
        return sid

    def __getitem__(self, name: str) -> np.ndarray:
        """Samples of signal ``name``: array (n_samples, width)."""
        sid = self._signal_id(name)
        return self._arrays()[2][:, self._columns[sid]]

    def state(self, path: str) -> np.ndarray:
        """Continuous state samples of the leaf at ``path``: (n_samples, n_states)."""
        leaf = self.flat.leaf(path)
        return self._arrays()[1][:, self.layout.xc[leaf.index]]

    def sample(self, name: str, times: Union[float, Sequence[float], np.ndarray]) -> np.ndarray:
        """Dense output: signal ``name`` at arbitrary ``times`` (n, width)."""
        sid = self._signal_id(name)
        sl = self._columns[sid]
        t = np.atleast_1d(np.asarray(times, dtype=float))
        if not self._t:
            raise DiagramError("the result is empty")
        starts = np.array([seg[0] for seg in self._t])
        ends = np.array([seg[-1] for seg in self._t])
        firsts = np.array([seg[0, sl] for seg in self._s])
        lasts = np.array([seg[-1, sl] for seg in self._s])
        idx = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(starts) - 1)
        point = ends[idx] <= starts[idx]  # a piece of one instant gives its value
        at_start = (t == starts[idx]) & ~point  # exact at the recorded ends
        at_end = (t == ends[idx]) | point
        out = np.empty((t.size, sl.stop - sl.start))
        inner = ~(at_start | at_end)
        for size in {len(self._t[i]) for i in np.unique(idx[inner])}:  # pieces with ``size`` samples
            mask = inner & (np.array([len(seg) for seg in self._t])[idx] == size)
            out[mask] = self._interpolate(sl, idx[mask], t[mask])
        out[at_start] = firsts[idx[at_start]]
        out[at_end] = lasts[idx[at_end]]
        return out

    def _interpolate(self, sl: slice, pieces: np.ndarray, t: np.ndarray) -> np.ndarray:
        """Signal columns ``sl`` at times ``t`` inside ``pieces`` (all of one size), by their Chebyshev series.

        The same arithmetic as :func:`~blockrc.simulation.history.evaluate` (Clenshaw, as
        ``numpy.polynomial.chebyshev.chebval``), for all times at once.
        """
        used, where = np.unique(pieces, return_inverse=True)
        coefs = np.array([fit(self._s[i][:, sl]) for i in used])[where]  # times x nodes x width
        a = np.array([self._t[i][0] for i in used])[where][:, None]
        b = np.array([self._t[i][-1] for i in used])[where][:, None]
        x = (2.0 * t[:, None] - (a + b)) / (b - a)
        if coefs.shape[1] == 2:
            c0, c1 = coefs[:, 0], coefs[:, 1]
        else:
            x2 = 2 * x
            c0, c1 = coefs[:, -2], coefs[:, -1]
            for i in range(3, coefs.shape[1] + 1):
                c0, c1 = coefs[:, -i] - c1, c0 + c1 * x2
        values = c0 + c1 * x
        firsts = np.array([self._s[i][0, sl] for i in used])[where]
        flat = np.array([np.ptp(self._s[i][:, sl], axis=0) == 0 for i in used])[where]  # held signals stay exact
        return np.where(flat, firsts, values)

    def to_numpy(self, names: Optional[Iterable[str]] = None) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """``(time, {name: samples})`` for the given (default: all) signals."""
        names = list(names) if names is not None else [s.name for s in self._kept()]
        return self.time, {n: self[n] for n in names}

    def columns(self, names: Optional[Iterable[str]] = None) -> tuple[list[str], np.ndarray]:
        """Column headers and a 2-D table (time first), one column per component."""
        t, data = self.to_numpy(names)
        headers = ["time"]
        cols = [t[:, None]]
        for n, v in data.items():
            headers += [n] if v.shape[1] == 1 else [f"{n}[{i}]" for i in range(v.shape[1])]
            cols.append(v)
        return headers, np.hstack(cols)

    def to_csv(self, path: Union[str, Path], names: Optional[Iterable[str]] = None) -> Path:
        """Write the signals to a CSV file (one column per component)."""
        headers, table = self.columns(names)
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        with path.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(headers)
            w.writerows(table.tolist())
        return path

    def plot(self, names: Optional[Sequence[str]] = None, ax: Any = None, path: Optional[Union[str, Path]] = None) -> Any:
        """Plot signals against time (matplotlib); save to ``path`` if given."""
        import matplotlib

        if path is not None:
            matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        names = list(names) if names is not None else [s.name for s in self._kept() if s.leaf >= 0][:8]
        if ax is None:
            fig, ax = plt.subplots(figsize=(8, 4.5))
        else:
            fig = ax.figure
        t = self.time
        for n in names:
            v = self[n]
            for i in range(v.shape[1]):
                ax.plot(t, v[:, i], label=n if v.shape[1] == 1 else f"{n}[{i}]")
        ax.set_xlabel("time [s]")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize="small")
        if path is not None:
            fig.tight_layout()
            fig.savefig(path, dpi=120)
            plt.close(fig)
        return ax

    def __repr__(self) -> str:
        return f"SimulationResult({len(self.time)} samples, {len(self.flat.signals)} signals, engine={self.engine!r})"
