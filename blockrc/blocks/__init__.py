"""The block library: one block per module."""

from .constant import Constant
from .gain import Gain
from .integrator import Integrator
from .zero_order_hold import ZeroOrderHold

__all__ = ["Constant", "Gain", "Integrator", "ZeroOrderHold"]
