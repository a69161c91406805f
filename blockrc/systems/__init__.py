"""Reusable subsystems built from library blocks (diagrams returned by factories)."""

from .bspline_generator import bspline_generator, derivative_names, steady_state_signal

__all__ = ["bspline_generator", "derivative_names", "steady_state_signal"]
