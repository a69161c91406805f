"""Simulation: the hybrid scheduler, its engines and results."""

from .options import SimulationOptions
from .result import SimulationResult
from .simulator import Simulator, compiled_available, simulate
from .batch import simulate_batch

__all__ = ["SimulationOptions", "SimulationResult", "Simulator", "simulate", "compiled_available", "simulate_batch"]
