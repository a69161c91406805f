"""One entry point for FMU blocks: pick the interface, build the block."""

from __future__ import annotations

from typing import Any, Optional, Union

from ...framework.sample_time import TimeLike
from .archive import KIND_TITLES, FmuArchive, open_fmu
from .co_simulation import CoSimulationFmu
from .errors import FmuError
from .model_exchange import ModelExchangeFmu


def fmu_block(
    name: str, path: Any, kind: Optional[str] = None, *, communication_period_s: Optional[TimeLike] = None,
    **options: Any,
) -> Union[CoSimulationFmu, ModelExchangeFmu]:
    """An FMU as a block: Co-Simulation (periodic) or Model Exchange (continuous).

    Parameters
    ----------
    name : str
        Block name.
    path : str or Path
        The ``.fmu`` file.
    kind : {"cs", "me"}, optional
        The interface. Default: Model Exchange when the FMU has only that, else
        Co-Simulation.
    communication_period_s : float, optional
        Communication step of a Co-Simulation FMU [s].
    **options
        ``parameters``, ``start_values``, ``port_map``, ``build_from_sources``
        and, for the interfaces that have them, ``offset_s``,
        ``direct_feedthrough`` and ``interpolate_inputs`` (Co-Simulation) or
        ``ignore_event_indicators`` (Model Exchange).

    Examples
    --------
    >>> plant = fmu_block("plant", "fmus/arm_cs_fmi2.fmu", "cs", communication_period_s=0.001)  # doctest: +SKIP
    >>> plant.input_names, plant.output_names  # doctest: +SKIP
    (('tau',), ('q', 'qd'))
    """
    archive = path if isinstance(path, FmuArchive) else open_fmu(path)
    if kind is not None and not isinstance(kind, str):
        raise FmuError("unknown FMU interface", block=name, fmu=archive.label, expected=list(KIND_TITLES),
                       found=repr(kind)[:80])
    if kind is None:
        kind = "cs" if "cs" in archive.kinds else "me"
    if kind == "cs":
        return CoSimulationFmu(name, archive, communication_period_s, **options)
    if kind == "me":
        if communication_period_s is not None:
            raise FmuError("a Model Exchange FMU has no communication period", block=name, fmu=archive.label,
                           parameter="communication_period_s", hint="leave it out, or use kind='cs'")
        return ModelExchangeFmu(name, archive, **options)
    raise FmuError("unknown FMU interface", block=name, fmu=archive.label, expected=list(KIND_TITLES), found=repr(kind))


__all__ = ["fmu_block"]
