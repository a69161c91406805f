"""blockrc through its public API: ``build_scheme`` once, then ``simulate(diagram, 45.0)``."""

from __future__ import annotations

import time
from typing import Optional

import numpy as np

from blockrc import simulate
from blockrc.paper import PaperCase
from blockrc.paper.runs import build_scheme
from blockrc.simulation import SimulationOptions

from ..paper_rc import RcRun
from . import Prepared

NAME = "blockrc"


def build_diagram():
    """The case's RC diagram: nominal model (gamma = 0, seed 0)."""
    return build_scheme(PaperCase.from_file(), "rc", 0.0, 0)


def prepare(run: RcRun, grid: np.ndarray, options: Optional[SimulationOptions] = None) -> Prepared:
    """Build the diagram and run it once (compiles; not timed); the timed call is one ``simulate``."""
    start = time.perf_counter()
    diagram = build_diagram()
    stop = run.stop_time_s
    simulate(diagram, stop, options=options)
    setup = time.perf_counter() - start
    if options is None:
        label = "default options"
    elif options.whole_run:
        label = f"method=rk4, step_s={options.step_s:g}, jit={options.jit}, record={options.record}"
    else:
        label = f"rtol={options.rtol:g}, atol={options.atol:g}" + (f", method={options.method}" if options.method else "")

    def timed():
        return simulate(diagram, stop, options=options)

    def q_on_grid(result) -> np.ndarray:
        return np.asarray(result.sample("q", grid))

    return Prepared(timed, [f"simulate(diagram, {stop:g}) with {label}; q from result.sample (dense output)"],
                    setup, q_on_grid)


def prepare_build_and_first(run: RcRun, grid: np.ndarray, options: Optional[SimulationOptions] = None) -> Prepared:
    """The timed call builds a new diagram and simulates it once (build, flatten, compile, run).

    Derived artefacts are cached per diagram object, so every call compiles afresh
    (within one warm process: imports and CasADi's own start-up are not counted).
    """
    stop = run.stop_time_s

    def timed():
        return simulate(build_diagram(), stop, options=options)

    def q_on_grid(result) -> np.ndarray:
        return np.asarray(result.sample("q", grid))

    label = "default options" if options is None else f"rtol={options.rtol:g}, atol={options.atol:g}"
    return Prepared(timed, [f"build_scheme + simulate on a new diagram each run (warm process), {label}"],
                    0.0, q_on_grid)
