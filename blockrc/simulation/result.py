"""Simulation results: named signals over time, dense output, CSV and plots."""

from __future__ import annotations

import csv
import difflib
from pathlib import Path
from typing import Any, Iterable, Optional, Sequence, Union, overload

import numpy as np

from ..errors import DiagramError, ParameterError, UnknownPortError
from ..framework.flat import FlatSystem
from ..framework.layout import Layout
from .event_record import Event, sample_event
from .history import evaluate, fit


class SimulationResult:
    """Time, signals and states of one run.

    Samples are taken at the Chebyshev-Lobatto nodes of every integration interval
    (so an event instant appears twice: the value just before and just after it).
    :meth:`sample` evaluates any signal at any time from the per-interval
    polynomials (dense output, right-continuous at events).

    Access reads like python-control's time responses: :attr:`time`,
    :attr:`outputs` and :attr:`states` (signals by rows), :attr:`output_labels`,
    :attr:`state_labels`, :meth:`to_pandas`; ``result[name]`` gives one signal by
    name, ``(n_samples, width)``.

    Examples
    --------
    >>> r = simulate(diagram, 1.0)                       # doctest: +SKIP
    >>> r.time, r["plant.y"]                             # doctest: +SKIP
    >>> r.outputs, r.output_labels, r.states             # doctest: +SKIP
    >>> r.sample("plant.y", np.linspace(0, 1, 101))      # doctest: +SKIP
    >>> r.sample(np.linspace(0, 1, 101))["y"]            # doctest: +SKIP
    >>> r.to_pandas()                                    # doctest: +SKIP
    """

    def __init__(self, flat: FlatSystem, layout: Layout) -> None:
        self.flat = flat
        self.layout = layout
        self._t: list[np.ndarray] = []
        self._x: list[np.ndarray] = []
        self._s: list[np.ndarray] = []
        self._sizes: list[Any] = []  # the samples of each piece in a segment (an int: one piece)
        self._cache: Optional[tuple[np.ndarray, np.ndarray, np.ndarray]] = None
        self._piece_rows: Optional[tuple[np.ndarray, np.ndarray, np.ndarray]] = None
        self._samples: list[float] = []  # the sample instants [s], in order
        self._named: list[tuple[int, Event]] = []  # (sample instants before it, a block's event)
        self._events: Optional[list[float]] = None  # the merged list, made when asked for
        self.engine = ""
        #: Ids of the recorded signals (``SimulationOptions.record``); None: every signal.
        self.recorded: Optional[tuple[int, ...]] = None
        self._columns: list[slice] = layout.signal  # where each signal is in the appended arrays
        self._width = layout.n_signals

    # ------------------------------------------------------------ events
    @property
    def events(self) -> list[float]:
        """The processed events in order: each an :class:`Event` (a float, its time
        [s], with ``kind`` "sample", "time" or "state", and the ``block`` and
        ``name`` of a block's event)."""
        if self._events is None:
            merged: list[float] = []
            done = 0
            for before, event in self._named:
                merged.extend(sample_event(t) for t in self._samples[done:before])
                merged.append(event)
                done = before
            merged.extend(sample_event(t) for t in self._samples[done:])
            self._events = merged
        return self._events

    @events.setter
    def events(self, events: Iterable[float]) -> None:
        self._samples, self._named, self._events = [], [], None
        for e in events:
            if isinstance(e, Event) and e.kind != "sample":
                self.add_event(e)
            else:
                self.add_sample_instant(float(e))

    @property
    def sample_instants(self) -> np.ndarray:
        """The sample instants of the run [s] (the events of kind "sample")."""
        return np.array(self._samples)

    def add_sample_instant(self, t: float) -> None:
        """Record a sample instant (kept as a float: a run may have millions)."""
        self._samples.append(t)
        self._events = None

    def add_event(self, event: Event) -> None:
        """Record a block's time or state event."""
        self._named.append((len(self._samples), event))
        self._events = None

    def recent_events(self, count: int) -> list[Event]:
        """The last ``count`` events of blocks (time and state events), oldest first."""
        return [e for _, e in self._named[-count:]]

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
        self._cache = self._piece_rows = None

    def append(self, times: np.ndarray, xc: np.ndarray, signals: np.ndarray, sizes: Optional[np.ndarray] = None) -> None:
        """Append one piece: its samples' times, continuous states and signals (rows);
        or consecutive pieces of ``sizes`` samples each."""
        self._t.append(times)
        self._x.append(xc)
        self._s.append(signals)
        self._sizes.append(len(times) if sizes is None else sizes)
        self._cache = self._piece_rows = None

    def append_steps(self, times: np.ndarray, signals: np.ndarray) -> None:
        """Append ``len(signals)`` pieces that hold values (a diagram without continuous
        state between sample hits): piece ``k`` is ``[times[k], times[k + 1]]`` with
        ``signals[k]`` at both ends."""
        n = len(signals)
        if n == 0:
            return
        self._t.append(np.repeat(times, 2)[1:-1])
        self._x.append(np.zeros((2 * n, self.layout.nx)))
        self._s.append(np.repeat(signals, 2, axis=0))
        self._sizes.append(np.full(n, 2))
        self._cache = self._piece_rows = None

    @property
    def empty(self) -> bool:
        """Whether nothing was recorded yet."""
        return not self._t

    def drop_last(self) -> None:
        """Remove the last recorded segment."""
        for seq in (self._t, self._x, self._s, self._sizes):
            seq.pop()
        self._cache = self._piece_rows = None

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
        sid = self._signal(name).id
        if not self._is_recorded(sid):
            raise DiagramError(
                "the signal was not recorded", signal=name,
                found="recorded: " + ", ".join(s.name for s in self._kept()),
                hint="simulate with record=None (every signal) or add the signal to record=",
            )
        return sid

    @property
    def output_names(self) -> list[str]:
        """Names of the diagram's exported outputs, in export order."""
        return list(self.flat.outputs)

    @property
    def signal_names(self) -> list[str]:
        """Names of every block output ``top/sub/block.port`` (and exported input), in evaluation order of ids."""
        return [s.name for s in self.flat.signals]

    @property
    def output_labels(self) -> list[str]:
        """One label per exported output component: ``y``, or ``q[0]``, ``q[1]`` (python-control's names)."""
        return [label for name in self.flat.outputs for label in _labels(name, self.flat.signal(name).width)]

    @property
    def state_labels(self) -> list[str]:
        """One label per continuous state component: the leaf's path, ``path[i]`` when it has several."""
        labels = [f"x{i}" for i in range(self.layout.nx)]
        for leaf in self.flat.leaves:
            sl = self.layout.xc[leaf.index]
            for j, i in enumerate(range(sl.start, sl.stop)):
                labels[i] = leaf.path if sl.stop - sl.start == 1 else f"{leaf.path}[{j}]"
        return labels

    @property
    def outputs(self) -> np.ndarray:
        """Exported outputs, ``(n_output_components, n_samples)`` (python-control's ``outputs`` layout).

        Row ``i`` is :attr:`output_labels` ``[i]``; ``result["y"]`` gives the same
        values as ``(n_samples, width)``.
        """
        parts = [self[name] for name in self.flat.outputs]
        return np.hstack(parts).T if parts else np.zeros((0, self.time.size))

    @property
    def states(self) -> np.ndarray:
        """Continuous states, ``(n_states, n_samples)``; row ``i`` is :attr:`state_labels` ``[i]``."""
        return self._arrays()[1].T

    def __getitem__(self, name: str) -> np.ndarray:
        """Samples of signal ``name``: array (n_samples, width).

        ``name`` is an exported output (``"y"``) or a block output ``"path.port"``
        (the top diagram's name may be left out). An unknown name raises
        :class:`~blockrc.errors.UnknownPortError` listing the exported outputs and
        the nearest block outputs.
        """
        sid = self._signal_id(name)
        return self._arrays()[2][:, self._columns[sid]]

    def _signal(self, name: str) -> Any:
        try:
            return self.flat.signal(name)
        except (DiagramError, TypeError) as exc:
            candidates = self.signal_names + self.output_names
            top = f"{self.flat.diagram.name}/"
            short = [c[len(top):] if c.startswith(top) else c for c in candidates]
            query = str(name)[len(top):] if str(name).startswith(top) else str(name)
            near = difflib.get_close_matches(query, short, n=5, cutoff=0.3)
            listed = near or [s for s in short if s not in self.output_names][:5]
            context = dict(getattr(exc, "context", {}))
            raise UnknownPortError(
                "unknown signal: no signal of this name in the result",
                signal=repr(name), block=context.get("block"),
                expected="an exported output or a block output 'path.port'",
                outputs=", ".join(self.output_names) or "none",
                block_outputs=context.get("block_outputs"),
                **{"nearest block outputs": ", ".join(near)} if near else {},
            ) from exc

    def state(self, path: str) -> np.ndarray:
        """Continuous state samples of the leaf at ``path``: (n_samples, n_states)."""
        leaf = self.flat.leaf(path)
        return self._arrays()[1][:, self.layout.xc[leaf.index]]

    @overload
    def sample(self, name: str, times: Union[float, Sequence[float], np.ndarray]) -> np.ndarray: ...

    @overload
    def sample(self, name: Union[float, Sequence[float], np.ndarray], times: None = None) -> dict[str, np.ndarray]: ...

    def sample(
        self, name: Union[str, float, Sequence[float], np.ndarray], times: Optional[Union[float, Sequence[float], np.ndarray]] = None,
    ) -> Union[np.ndarray, dict[str, np.ndarray]]:
        """Dense output at arbitrary times inside the run.

        ``sample(name, times)`` gives signal ``name`` at ``times``, shape
        ``(n, width)``; ``sample(times)`` gives every recorded signal, a dict
        ``{name: (n, width)}`` of the exported outputs then every block output (the
        columns of :meth:`to_csv`). At a sample instant the value just after it is
        returned (right-continuous); times outside ``[time[0], time[-1]]`` raise
        :class:`~blockrc.errors.ParameterError` (there is no extrapolation).
        """
        if times is None:
            if isinstance(name, str):
                raise ParameterError("sample() needs the times", parameter="times", found=f"sample({name!r})",
                                     hint="sample(name, times) for one signal, sample(times) for all")
            return {n: self.sample(n, name) for n in self._default_names()}
        if not isinstance(name, str):
            raise ParameterError("sample(name, times): the name comes first", parameter="name", found=repr(name))
        sid = self._signal_id(name)
        sl = self._columns[sid]
        t = np.atleast_1d(np.asarray(times, dtype=float))
        if not self._t:
            raise DiagramError("the result is empty")
        first, last = float(self._t[0][0]), float(self._t[-1][-1])
        outside = (t < first) | (t > last) | ~np.isfinite(t)
        if outside.any():
            bad = t[outside]
            raise ParameterError(
                "sample times outside the run (dense output does not extrapolate)", parameter="times",
                expected=f"times in [{first:g}, {last:g}] s", found=f"{bad.size} time(s), e.g. {bad[0]:g} s",
                hint="simulate longer, or sample inside the run",
            )
        first_row, last_row, sizes = self._pieces()
        times_all, _, signals_all = self._arrays()
        starts, ends = times_all[first_row], times_all[last_row]
        idx = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(starts) - 1)
        point = ends[idx] <= starts[idx]  # a piece of one instant gives its value
        at_start = (t == starts[idx]) & ~point  # exact at the recorded ends
        at_end = (t == ends[idx]) | point
        out = np.empty((t.size, sl.stop - sl.start))
        inner = ~(at_start | at_end)
        for size in np.unique(sizes[idx[inner]]):  # pieces with ``size`` samples
            mask = inner & (sizes[idx] == size)
            out[mask] = self._interpolate(sl, first_row, int(size), idx[mask], t[mask])
        out[at_start] = signals_all[first_row[idx[at_start]], sl]
        out[at_end] = signals_all[last_row[idx[at_end]], sl]
        return out

    def _pieces(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Row of the first and last sample of every recorded piece, and its size."""
        if self._piece_rows is None:
            sizes = np.concatenate([np.atleast_1d(n) for n in self._sizes]).astype(int)
            last = np.cumsum(sizes) - 1
            self._piece_rows = (last - sizes + 1, last, sizes)
        return self._piece_rows

    def _default_names(self) -> list[str]:
        """The exported outputs, then every block output: the default columns of tables and CSV."""
        outputs = [n for n in self.output_names if self._is_recorded(self.flat.outputs[n])]
        return outputs + [s.name for s in self._kept() if s.leaf >= 0]

    def _interpolate(self, sl: slice, first_row: np.ndarray, size: int, pieces: np.ndarray, t: np.ndarray) -> np.ndarray:
        """Signal columns ``sl`` at times ``t`` inside ``pieces`` (all of ``size`` samples, the first at
        ``first_row``), by their Chebyshev series.

        The same arithmetic as :func:`~blockrc.simulation.history.evaluate` (Clenshaw, as
        ``numpy.polynomial.chebyshev.chebval``), for all times at once.
        """
        times_all, _, signals_all = self._arrays()
        used, where = np.unique(pieces, return_inverse=True)
        rows = [signals_all[first_row[i]:first_row[i] + size, sl] for i in used]
        coefs = np.array([fit(r) for r in rows])[where]  # times x nodes x width
        a = times_all[first_row[used]][where][:, None]
        b = times_all[first_row[used] + size - 1][where][:, None]
        x = (2.0 * t[:, None] - (a + b)) / (b - a)
        if coefs.shape[1] == 2:
            c0, c1 = coefs[:, 0], coefs[:, 1]
        else:
            x2 = 2 * x
            c0, c1 = coefs[:, -2], coefs[:, -1]
            for i in range(3, coefs.shape[1] + 1):
                c0, c1 = coefs[:, -i] - c1, c0 + c1 * x2
        values = c0 + c1 * x
        firsts = np.array([r[0] for r in rows])[where]
        flat = np.array([np.ptp(r, axis=0) == 0 for r in rows])[where]  # held signals stay exact
        return np.where(flat, firsts, values)

    def to_numpy(self, names: Optional[Iterable[str]] = None) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """``(time, {name: samples})`` for the given (default: exported outputs, then every block output) signals."""
        names = list(names) if names is not None else self._default_names()
        return self.time, {n: self[n] for n in names}

    def columns(
        self, names: Optional[Iterable[str]] = None, times: Optional[np.ndarray] = None
    ) -> tuple[list[str], np.ndarray]:
        """Column headers and a 2-D table (time first), one column per component:
        at the recorded samples, or at ``times`` (dense output, right-continuous
        at sample instants)."""
        if times is None:
            t, data = self.to_numpy(names)
        else:
            t = np.asarray(times, dtype=float).reshape(-1)
            chosen = list(names) if names is not None else self._default_names()
            data = {n: self.sample(n, t) for n in chosen}
        headers = ["time"]
        cols = [t[:, None]]
        for n, v in data.items():
            headers += _labels(n, v.shape[1])
            cols.append(v)
        return headers, np.hstack(cols)

    def to_csv(
        self, path: Union[str, Path], names: Optional[Iterable[str]] = None, times: Optional[np.ndarray] = None
    ) -> Path:
        """Write signals to a CSV file, one column per component.

        Default columns: ``time``, the exported outputs, then every block output
        (``top/sub/block.port``); ``names`` picks others. Rows: the recorded
        samples, or the instants ``times`` (e.g. a uniform output grid). Values
        are written with ``repr`` (they read back bit for bit).
        """
        headers, table = self.columns(names, times)
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        with path.open("w", newline="") as fh:
            csv.writer(fh, lineterminator="\n").writerow(headers)
            for start in range(0, table.shape[0], 4096):  # join rows in C: about twice csv.writer's speed
                rows = table[start:start + 4096].tolist()
                fh.write("".join(",".join(map(repr, row)) + "\n" for row in rows))
        return path

    def to_pandas(self, names: Optional[Iterable[str]] = None, *, states: bool = False) -> Any:
        """The run as a ``pandas.DataFrame``, one column per component, like python-control's ``to_pandas``.

        Columns: ``time``, then the signals (default: the exported outputs, then every
        block output, exactly the columns of :meth:`to_csv`), then with
        ``states=True`` the continuous states (:attr:`state_labels`). The index is
        the sample number (a sample instant appears twice, see :attr:`time`).
        """
        import pandas as pd

        headers, table = self.columns(names)
        frame = pd.DataFrame(table, columns=headers)
        if states and self.layout.nx:
            frame = pd.concat([frame, pd.DataFrame(self.states.T, columns=self.state_labels)], axis=1)
        return frame

    def unit(self, name: str) -> Optional[str]:
        """Unit of signal ``name`` as the blocks declare it (``None`` if none is declared)."""
        from ..framework.units import signal_units

        return signal_units(self.flat).get(self._signal(name).id)

    def plot(self, names: Optional[Sequence[str]] = None, ax: Any = None, path: Optional[Union[str, Path]] = None) -> Any:
        """Plot signals against time (matplotlib), one axis per unit; save to ``path`` if given.

        Signals are grouped by their unit (:meth:`unit`): each unit gets its own
        axis, labelled with it, stacked with a shared time axis; signals without a
        declared unit share one axis. Each axis has its legend outside the data, to
        the right. With ``ax`` given, everything goes on that one axis. Returns the
        axes (one, or an array).
        """
        import matplotlib

        if path is not None:
            matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        names = list(names) if names is not None else [s.name for s in self._kept() if s.leaf >= 0][:8]
        groups: dict[Optional[str], list[str]] = {}
        for n in names:
            groups.setdefault(self.unit(n), []).append(n)
        order = [u for u in groups if u is not None] + ([None] if None in groups else [])
        if ax is not None:
            fig, axes = ax.figure, [ax] * len(order)
        else:
            fig, axes_array = plt.subplots(len(order) or 1, 1, figsize=(9, 1.2 + 2.4 * max(len(order), 1)),
                                           sharex=True, squeeze=False, constrained_layout=True)
            axes = list(axes_array[:, 0])
        t = self.time
        for axis, unit in zip(axes, order):
            for n in groups[unit]:
                v = self[n]
                for i in range(v.shape[1]):
                    axis.plot(t, v[:, i], label=n if v.shape[1] == 1 else f"{n}[{i}]")
            axis.set_ylabel(f"[{unit}]" if unit else "(no unit declared)")
            axis.grid(True, alpha=0.3)
            axis.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small", borderaxespad=0.0)
        axes[-1].set_xlabel("time [s]")
        if path is not None:
            fig.savefig(path, dpi=120, bbox_inches="tight")
            plt.close(fig)
        return axes[0] if len(axes) == 1 else np.array(axes)

    def __repr__(self) -> str:
        return f"SimulationResult({len(self.time)} samples, {len(self.flat.signals)} signals, engine={self.engine!r})"


def _labels(name: str, width: int) -> list[str]:
    """Column labels of a signal: ``name``, or ``name[0]``, ``name[1]``, ... when wider than one."""
    return [name] if width == 1 else [f"{name}[{i}]" for i in range(width)]
