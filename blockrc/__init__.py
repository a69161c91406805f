"""blockrc: block diagrams for control engineers.

Declarative multirate diagrams (continuous and discrete blocks, CasADi symbolic
blocks), an exact hybrid scheduler with a compiled path, FMI import/export and the
analysis of repetitive control loops.
"""

from .errors import BlockrcError
from .framework import (
    BlockState,
    ConstantSampleTime,
    Context,
    Continuous,
    Diagram,
    DiagramBuilder,
    Inherited,
    LeafBlock,
    Periodic,
    SameAs,
)
from .blocks import *  # noqa: F401,F403 - the block library is part of the top-level API
from .blocks import __all__ as _blocks_all
from .simulation import SimulationOptions, SimulationResult, Simulator, simulate, simulate_batch

__version__ = "0.1.0"

__all__ = [
    "BlockrcError", "BlockState", "ConstantSampleTime", "Context", "Continuous", "Diagram", "DiagramBuilder",
    "Inherited", "LeafBlock", "Periodic", "SameAs", "SimulationOptions", "SimulationResult", "Simulator",
    "simulate", "simulate_batch", *_blocks_all,
]
