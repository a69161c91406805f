"""FMI: export of blockrc models as FMUs (:mod:`blockrc.fmi.export`) and FMUs as
blocks of a diagram (:mod:`blockrc.fmi.importing`)."""

from typing import Any

from ..deprecation import moved_attribute
from .importing import CoSimulationFmu, FmuRunError, ModelExchangeFmu, fmu_block, open_fmu

__all__ = ["CoSimulationFmu", "FmuRunError", "ModelExchangeFmu", "fmu_block", "open_fmu"]

#: Names that moved to the paper's package (kept one release, with a warning).
_MOVED = {"arm_plant_from_fmu": "blockrc.paper.arm_fmu:arm_plant_from_fmu"}


def __getattr__(name: str) -> Any:
    return moved_attribute(__name__, name, _MOVED)
