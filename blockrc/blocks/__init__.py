"""The block library: one block per module.

Sources: :class:`Constant`, :class:`Step`, :class:`Sine`, :class:`Clock`,
:class:`SequenceSource`, :class:`Enable`.
Static maps: :class:`Gain`, :class:`Sum`, :class:`Product`, :class:`Saturation`,
:class:`Mux`, :class:`Demux`, :class:`Selector`.
Continuous dynamics: :class:`Integrator`, :class:`StateSpace`,
:class:`TransferFunction`, :class:`MovingAverage`, :class:`TransportDelay`,
:class:`LagDifference`.
Discrete dynamics: :class:`ZeroOrderHold`, :class:`UnitDelay`, :class:`Delay`,
:class:`FIR`, :class:`DiscreteStateSpace`, :class:`DiscreteTransferFunction`,
:class:`InternalModel`.
User code: :class:`CasadiBlock` (symbolic), :class:`PythonFunction` (interpreted).
"""

from .casadi_block import CasadiBlock
from .clock import Clock
from .constant import Constant
from .delay import Delay
from .demux import Demux
from .discrete_state_space import DiscreteStateSpace
from .discrete_transfer_function import DiscreteTransferFunction
from .enable import Enable
from .fir import FIR
from .gain import Gain
from .integrator import Integrator
from .internal_model import InternalModel
from .lag_difference import LagDifference
from .moving_average import MovingAverage
from .mux import Mux
from .product import Product
from .python_function import PythonFunction
from .saturation import Saturation
from .selector import Selector
from .sequence_source import SequenceSource
from .sine import Sine
from .state_space import StateSpace
from .step import Step
from .sum import Sum
from .transfer_function import TransferFunction
from .transport_delay import TransportDelay
from .unit_delay import UnitDelay
from .zero_order_hold import ZeroOrderHold

__all__ = [
    "CasadiBlock", "Clock", "Constant", "Delay", "Demux", "DiscreteStateSpace",
    "DiscreteTransferFunction", "Enable", "FIR", "Gain", "Integrator", "InternalModel",
    "LagDifference", "MovingAverage", "Mux", "Product", "PythonFunction", "Saturation", "Selector",
    "SequenceSource", "Sine", "StateSpace", "Step", "Sum", "TransferFunction",
    "TransportDelay", "UnitDelay", "ZeroOrderHold",
]
