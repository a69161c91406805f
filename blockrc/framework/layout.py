"""Where each block's values live in the flat run-time vectors.

The simulation keeps a run's values in a few flat vectors (continuous state, held
outputs of periodic blocks, parameters, fixed external inputs, delay history). The
:class:`Layout` of a flattened diagram says which slice belongs to which block.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .flat import FlatSystem
from .events import TimeEvent, Witness
from .ports import DelayedInput


@dataclass(frozen=True)
class WitnessSlot:
    """One declared witness: which leaf, which witness, its slice of the guard vector."""

    leaf: int
    k: int  # index among the leaf's witnesses
    spec: Witness
    elements: slice  # slice of the flat vector of guard values


@dataclass(frozen=True)
class TimeEventSlot:
    """One declared time event: which leaf, which event, its index."""

    leaf: int
    k: int
    spec: TimeEvent
    index: int


@dataclass(frozen=True)
class DelaySlot:
    """One delayed read: which leaf, which delayed input, and its history slice."""

    leaf: int
    k: int  # index among the leaf's delayed inputs
    spec: DelayedInput
    width: int
    history: slice  # slice of the history parameter vector: [a, b, coefficients...]


class Layout:
    """Slices of the flat run-time vectors, per leaf and per signal.

    Parameters
    ----------
    flat : FlatSystem
        The flattened diagram.
    nodes : int
        Chebyshev nodes per integration interval (sets the history size).
    """

    def __init__(self, flat: FlatSystem, nodes: int) -> None:
        self.flat = flat
        self.nodes = nodes
        self.xc: list[slice] = []
        self.xd: list[slice] = []
        self.params: list[slice] = []
        self.param_shapes: list[dict[str, tuple[int, ...]]] = []
        nx_ = nxd = npar = 0
        for leaf in flat.leaves:
            n = leaf.block.initial_continuous_state.size
            self.xc.append(slice(nx_, nx_ + n))
            nx_ += n
            n = leaf.block.initial_discrete_state.size
            self.xd.append(slice(nxd, nxd + n))
            nxd += n
            shapes = {k: v.shape for k, v in leaf.block.parameters.items()}
            self.param_shapes.append(shapes)
            size = sum(int(np.prod(s)) if s else 1 for s in shapes.values())
            self.params.append(slice(npar, npar + size))
            npar += size
        self.nx = nx_
        self.n_xd = nxd
        self.n_params = npar
        self.signal: list[slice] = []
        off = 0
        for s in flat.signals:
            self.signal.append(slice(off, off + s.width))
            off += s.width
        self.n_signals = off
        self.held_signals = [sid for leaf in flat.leaves if leaf.is_periodic for sid in leaf.output_signals]
        self.held: dict[int, slice] = {}
        off = 0
        for sid in self.held_signals:
            w = flat.signals[sid].width
            self.held[sid] = slice(off, off + w)
            off += w
        self.n_held = off
        self.external: dict[str, slice] = {}
        off = 0
        for name, ext in flat.external_inputs.items():
            self.external[name] = slice(off, off + ext.width)
            off += ext.width
        self.n_external = off
        self.delays: list[DelaySlot] = []
        off = 0
        for leaf in flat.leaves:
            for k, spec in enumerate(leaf.block.delayed_inputs):
                w = leaf.input_widths[spec.port_index]
                size = 2 + w * nodes
                self.delays.append(DelaySlot(leaf.index, k, spec, w, slice(off, off + size)))
                off += size
        self.n_history = off
        self.witnesses: list[WitnessSlot] = []
        off = 0
        rising, falling = [], []
        for leaf in flat.leaves:
            for k, witness in enumerate(leaf.block.witnesses):
                w = leaf.witness_widths[k]
                self.witnesses.append(WitnessSlot(leaf.index, k, witness, slice(off, off + w)))
                rising += [witness.direction.allows_rising] * w
                falling += [witness.direction.allows_falling] * w
                off += w
        #: Number of guard elements, and per element whether rising / falling crossings fire.
        self.n_witness = off
        self.witness_rising = np.array(rising, dtype=bool)
        self.witness_falling = np.array(falling, dtype=bool)
        self.time_events: list[TimeEventSlot] = []
        for leaf in flat.leaves:
            for k, event in enumerate(leaf.block.time_events):
                self.time_events.append(TimeEventSlot(leaf.index, k, event, len(self.time_events)))
        self.n_time_events = len(self.time_events)
        #: Leaves holding a run resource.
        self.resource_leaves = [leaf.index for leaf in flat.leaves if leaf.block.run_resource is not None]
        self.continuous_leaves = [leaf.index for leaf in flat.leaves if self.xc[leaf.index].stop > self.xc[leaf.index].start]

    def pack_params(self, leaf: int, values: dict[str, np.ndarray]) -> np.ndarray:
        """Flatten one leaf's parameters, column-major (CasADi's order)."""
        parts = [np.asarray(values[k], dtype=float).reshape(-1, order="F") for k in self.param_shapes[leaf]]
        return np.concatenate(parts) if parts else np.zeros(0)

    def unpack_params(self, leaf: int, vector: Any) -> dict[str, Any]:
        """Split a leaf's parameter vector (numeric or CasADi) back into named values."""
        out: dict[str, Any] = {}
        off = 0
        for name, shape in self.param_shapes[leaf].items():
            size = int(np.prod(shape)) if shape else 1
            chunk = vector[off : off + size]
            off += size
            if len(shape) == 2:
                out[name] = _reshape(chunk, shape)
            elif not shape:
                out[name] = chunk[0]
            else:
                out[name] = chunk
        return out


def _reshape(chunk: object, shape: tuple[int, ...]) -> object:
    if isinstance(chunk, np.ndarray):
        return chunk.reshape(shape, order="F")
    import casadi as ca

    return ca.reshape(chunk, shape[0], shape[1])
