"""The framework: blocks, ports, sample times, diagrams, contexts, physical quantities."""

from typing import Any

from ..deprecation import moved_attribute

from .block import BlockState, LeafBlock
from .context import Context
from .diagram import Diagram, DiagramBuilder
from .ports import PortRef, SameAs
from .quantities import Quantities, Quantity, StatePart
from .sample_time import ConstantSampleTime, Continuous, Inherited, Periodic, TickClock

__all__ = [
    "BlockState", "LeafBlock", "Context", "Diagram", "DiagramBuilder", "PortRef", "SameAs",
    "ConstantSampleTime", "Continuous", "Inherited", "Periodic", "TickClock", "Quantity", "Quantities", "StatePart",
]

#: Old names (kept one release, with a warning).
_MOVED = {"Constant": "blockrc.framework.sample_time:ConstantSampleTime"}


def __getattr__(name: str) -> Any:
    return moved_attribute(__name__, name, _MOVED)
