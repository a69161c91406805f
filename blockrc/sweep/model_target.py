"""A model file as a sweep target: build options and block parameters, measured signals.

A cell's names are of two kinds:

- ``name`` (no dot): an option of the model's ``build(**options)``. Cells with
  different build options get different diagrams (each built once per worker).
- ``block/path.param`` (a dot): the parameter ``param`` of the leaf block at
  ``block/path`` (the top diagram's name may be left out), set on the context;
  cells that differ only in these share one diagram.

Metrics are named ``final:SIGNAL`` (the value just after the last recorded
instant) and ``max_abs:SIGNAL`` (max of ``|signal|`` over the recorded
samples); a signal is an exported output or ``path.port``, as in ``SIGNALS``.
A signal of width 1 gives a number, a wider one a list.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Hashable, Iterable, Optional, Sequence, Union, cast

import numpy as np

from ..model_file import ModelFile, load_model, parse_model_options
from ..deprecation import no_other_keywords, renamed_keywords, required_value
from ..errors import ParameterError
from ..framework.context import Context
from ..simulation import SimulationOptions, SimulationResult
from .cells import Cell
from .target import Prepared, SweepTarget

METRIC_KINDS = ("final", "max_abs")

_MODELS: dict[str, ModelFile] = {}


@dataclass(frozen=True)
class Metric:
    """One measured quantity: ``kind`` of ``signal`` (see the module docstring)."""

    kind: str
    signal: str

    def __post_init__(self) -> None:
        if self.kind not in METRIC_KINDS:
            raise ParameterError("unknown metric", parameter="metric", expected=f"one of {list(METRIC_KINDS)}",
                                 found=repr(self.kind))

    @property
    def name(self) -> str:
        return f"{self.kind}:{self.signal}"

    @classmethod
    def parse(cls, text: str) -> "Metric":
        """``"final:y"`` or ``"max_abs:plant.y"``."""
        kind, sep, signal = text.partition(":")
        if not sep or not signal:
            raise ParameterError("a metric is KIND:SIGNAL", parameter="metric",
                                 expected="final:NAME or max_abs:NAME", found=repr(text))
        return cls(kind, signal)

    def evaluate(self, result: SimulationResult) -> Any:
        samples = np.asarray(result[self.signal], dtype=float)
        value = samples[-1] if self.kind == "final" else np.max(np.abs(samples), axis=0)
        return float(value[0]) if value.size == 1 else [float(v) for v in value]


def is_context_parameter(name: str) -> bool:
    """Whether a cell name addresses a block parameter (``path.param``) rather than a build option."""
    return "." in name


def _model(path: str) -> ModelFile:
    if path not in _MODELS:
        _MODELS[path] = load_model(path)
    return _MODELS[path]


class ModelFileTarget(SweepTarget):
    """Sweep target of a model file (see the module docstring).

    Parameters
    ----------
    path : str or Path
        The model file; workers load it from this path, so it must be readable
        where they run.
    metrics : sequence of Metric or str, optional
        What to measure; default ``final:`` of the model's ``SIGNALS``, else of its
        exported outputs.
    stop_time_s : float, optional
        End time [s]; default the model's ``STOP_TIME``, else 10 (``stop_time=``
        is its deprecated name).
    fixed_options : dict, optional
        Build options of every cell (already converted, e.g. from the command line).
    options : SimulationOptions, optional
        Simulation options.
    """

    def __init__(
        self, path: Union[str, Path], metrics: Optional[Sequence[Union[Metric, str]]] = None,
        stop_time_s: Optional[float] = None, fixed_options: Optional[dict[str, Any]] = None,
        options: Optional[SimulationOptions] = None, **deprecated: Any,
    ) -> None:
        renamed = renamed_keywords("ModelFileTarget", deprecated, {"stop_time": "stop_time_s"})
        no_other_keywords("ModelFileTarget", deprecated)
        stop_time_s = required_value("ModelFileTarget", "stop_time_s", stop_time_s, renamed)
        self.path = str(Path(path).resolve())
        model = _model(self.path)
        self.stop_time_s = float(stop_time_s if stop_time_s is not None else (model.stop_time or 10.0))
        if not self.stop_time_s > 0:
            raise ParameterError("the stop time must be positive", parameter="stop_time_s", found=self.stop_time_s)
        self.fixed_options = dict(fixed_options or {})
        self.options = options or SimulationOptions()
        if metrics:
            self.metrics = tuple(m if isinstance(m, Metric) else Metric.parse(m) for m in metrics)
        else:
            signals = model.signals or tuple(model.build(self.fixed_options).flat.outputs)
            if not signals:
                raise ParameterError("the model has no SIGNALS and no exported outputs to measure",
                                     parameter="metric", hint="give metrics such as final:block.y")
            self.metrics = tuple(Metric("final", s) for s in signals)

    def describe(self) -> dict[str, Any]:
        return {
            "kind": "model", "path": self.path, "stop_time": self.stop_time_s,
            "fixed_options": {k: str(v) for k, v in sorted(self.fixed_options.items())},
            "metrics": [m.name for m in self.metrics], "options": asdict(self.options),
        }

    def build_options(self, cell: Cell) -> dict[str, Any]:
        """The build options of a cell (fixed options, then the cell's own), converted to build()'s types."""
        given = {k: v for k, v in cell.items() if not is_context_parameter(k)}
        tokens: list[str] = []
        for name, value in given.items():
            tokens += [f"--{name}", str(value)]
        converted = parse_model_options(tokens, _model(self.path))
        return {**self.fixed_options, **converted}

    def structure_key(self, cell: Cell) -> Hashable:
        return tuple(sorted((k, v) for k, v in cell.items() if not is_context_parameter(k)))

    def validate(self, cell: Cell) -> None:
        """Build the cell's diagram and set its parameters here, so bad names fail before the sweep."""
        prepared = self.prepare(self.structure_key(cell))
        self.context_for(prepared, cell)
        for metric in self.metrics:
            prepared.diagram.flat.signal(metric.signal)

    def prepare(self, structure: Hashable) -> Prepared:
        cell = dict(cast(Iterable[tuple[str, Any]], structure))  # the key of structure_key: sorted (name, value) pairs
        return Prepared(_model(self.path).build(self.build_options(cell)))

    def context_for(self, prepared: Any, cell: Cell) -> Context:
        context = prepared.diagram.create_context()
        for name, value in cell.items():
            if is_context_parameter(name):
                path, _, parameter = name.rpartition(".")
                context.set_parameter(path, parameter, value)
        return context

    def stop_time(self, prepared: Any) -> float:
        return self.stop_time_s

    def measure(self, prepared: Any, cell: Cell, result: SimulationResult) -> dict[str, Any]:
        return {m.name: m.evaluate(result) for m in self.metrics}
