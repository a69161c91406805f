"""The framework: blocks, ports, sample times, diagrams, contexts, physical quantities."""

from .block import BlockState, LeafBlock
from .context import Context
from .diagram import Diagram, DiagramBuilder
from .ports import PortRef, SameAs
from .quantities import Quantities, Quantity, StatePart
from .sample_time import Constant, Continuous, Inherited, Periodic, TickClock

__all__ = [
    "BlockState", "LeafBlock", "Context", "Diagram", "DiagramBuilder", "PortRef", "SameAs",
    "Constant", "Continuous", "Inherited", "Periodic", "TickClock", "Quantity", "Quantities", "StatePart",
]
