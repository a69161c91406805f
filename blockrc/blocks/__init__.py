"""The block library: one block per module.

Sources: :class:`Constant`, :class:`Step`, :class:`PulseTrain`, :class:`Sine`,
:class:`Clock`, :class:`SequenceSource`, :class:`Enable`.
Static maps: :class:`Gain`, :class:`Sum`, :class:`Product`, :class:`Saturation`,
:class:`DeadZone`, :class:`Sign`, :class:`CoulombFriction`, :class:`Mux`,
:class:`Demux`, :class:`Selector`.
Switching (state events): :class:`Relay`, :class:`HitCrossing`; the
:class:`Integrator` with limits and reset.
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
from .coulomb_friction import CoulombFriction
from .dead_zone import DeadZone
from .delay import Delay
from .demux import Demux
from .discrete_state_space import DiscreteStateSpace
from .discrete_transfer_function import DiscreteTransferFunction
from .enable import Enable
from .fir import FIR
from .gain import Gain
from .hit_crossing import HitCrossing
from .integrator import Integrator
from .internal_model import InternalModel
from .lag_difference import LagDifference
from .moving_average import MovingAverage
from .mux import Mux
from .product import Product
from .pulse_train import PulseTrain
from .python_function import PythonFunction
from .relay import Relay
from .saturation import Saturation
from .selector import Selector
from .sequence_source import SequenceSource
from .sign import Sign
from .sine import Sine
from .state_space import StateSpace
from .step import Step
from .sum import Sum
from .transfer_function import TransferFunction
from .transport_delay import TransportDelay
from .unit_delay import UnitDelay
from .zero_order_hold import ZeroOrderHold

__all__ = [
    "CasadiBlock", "Clock", "Constant", "CoulombFriction", "DeadZone", "Delay", "Demux", "DiscreteStateSpace",
    "DiscreteTransferFunction", "Enable", "FIR", "Gain", "HitCrossing", "Integrator", "InternalModel",
    "LagDifference", "MovingAverage", "Mux", "Product", "PulseTrain", "PythonFunction", "Relay", "Saturation", "Selector",
    "SequenceSource", "Sign", "Sine", "StateSpace", "Step", "Sum", "TransferFunction",
    "TransportDelay", "UnitDelay", "ZeroOrderHold",
]
