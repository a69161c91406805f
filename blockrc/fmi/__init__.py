"""FMI: export of blockrc models as FMUs (:mod:`blockrc.fmi.export`) and FMUs as
blocks of a diagram (:mod:`blockrc.fmi.importing`)."""

from .importing import CoSimulationFmu, FmuRunError, ModelExchangeFmu, arm_plant_from_fmu, fmu_block, open_fmu

__all__ = ["CoSimulationFmu", "FmuRunError", "ModelExchangeFmu", "arm_plant_from_fmu", "fmu_block", "open_fmu"]
