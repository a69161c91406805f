"""FMUs as blocks of a diagram (FMI 2.0 and 3.0, Model Exchange and Co-Simulation).

Built on FMPy: ``fmpy.read_model_description``, ``fmpy.extract`` and FMPy's
``FMU2Model``/``FMU2Slave``/``FMU3Model``/``FMU3Slave``. See ``docs/fmi-import.md``.

* :func:`fmu_block` -- an FMU as a block, choosing the interface;
* :class:`CoSimulationFmu` -- periodic block, ``doStep`` at each hit;
* :class:`ModelExchangeFmu` -- continuous block, derivatives from the FMU;
* :func:`open_fmu` -- the checks and model description alone;
* :class:`FmuRunError` -- an FMU failed during a run (carries ``partial_result``).
"""

from typing import Any

from ...deprecation import moved_attribute
from .archive import FmuArchive, open_fmu
from .co_simulation import CoSimulationFmu
from .errors import FmuRunError
from .factory import fmu_block
from .instance import idle_libraries, live_instances
from .model_exchange import ModelExchangeFmu

__all__ = [
    "CoSimulationFmu", "FmuArchive", "FmuRunError", "ModelExchangeFmu", "fmu_block", "idle_libraries", "live_instances",
    "open_fmu",
]

#: Names that moved to the paper's package (kept one release, with a warning).
_MOVED = {"arm_plant_from_fmu": "blockrc.paper.arm_fmu:arm_plant_from_fmu"}


def __getattr__(name: str) -> Any:
    return moved_attribute(__name__, name, _MOVED)
