"""``modelDescription.xml`` (FMI 2.0 and 3.0) and FMI 3 ``buildDescription.xml``.

Written from the same :class:`~blockrc.fmi.export.variables.FmuVariables` as the C
variable table. Units are declared once in ``UnitDefinitions`` with their SI base
units where blockrc knows the symbols (:func:`blockrc.fmi.export.units.base_exponents`).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from datetime import datetime, timezone
from typing import Sequence

from ... import __version__
from .build import UNITY_SOURCE
from .units import base_exponents
from .variables import FmuVariable, FmuVariables

#: The log categories of every export (docs/fmi-export.md, "Logging").
LOG_CATEGORIES = {
    "logEvents": "each sample tick, state event and time event processed in event mode (with debug logging on)",
    "logStatusWarning": "warnings: a skipped time event, a communication point off the FMU's time",
    "logStatusError": "errors: refused values, failed evaluations, wrong calls",
}


@dataclass(frozen=True)
class DescriptionInfo:
    """What the model description says about the export as a whole."""

    model_name: str
    identifier: str
    token: str
    fmi_version: int
    interfaces: tuple[str, ...]  # ("me",), ("cs",) or ("me", "cs")
    description: str
    stop_time: float
    step_size: float
    tolerance: float
    output_derivatives: bool
    n_states: int
    n_indicators: int = 0


def sources(fmi_version: int) -> list[str]:
    """The C files to compile (``fmu.c`` includes the others)."""
    return [UNITY_SOURCE]


def _fmt(x: float) -> str:
    return repr(float(x))


def _units(parent: ET.Element, variables: FmuVariables) -> None:
    names = variables.units
    if not names:
        return
    defs = ET.SubElement(parent, "UnitDefinitions")
    for name in names:
        unit = ET.SubElement(defs, "Unit", name=name)
        base = base_exponents(name)
        if base is not None:
            ET.SubElement(unit, "BaseUnit", {k: str(v) for k, v in base.items()})


def _log_categories(parent: ET.Element) -> None:
    cats = ET.SubElement(parent, "LogCategories")
    for name, text in LOG_CATEGORIES.items():
        ET.SubElement(cats, "Category", name=name, description=text)


def _quantity_attributes(v: FmuVariable) -> dict[str, str]:
    q, out = v.quantity, {}
    if q.unit:
        out["unit"] = q.unit
    if q.min is not None:
        out["min"] = _fmt(q.min)
    if q.max is not None:
        out["max"] = _fmt(q.max)
    if q.nominal is not None and q.nominal > 0:
        out["nominal"] = _fmt(q.nominal)
    return out


def model_description(info: DescriptionInfo, variables: FmuVariables, deps: dict[int, list[int]]) -> bytes:
    """The ``modelDescription.xml`` bytes."""
    return _fmi2(info, variables, deps) if info.fmi_version == 2 else _fmi3(info, variables, deps)


def _root(info: DescriptionInfo, token_attr: str) -> ET.Element:
    return ET.Element("fmiModelDescription", {
        "fmiVersion": "2.0" if info.fmi_version == 2 else "3.0",
        "modelName": info.model_name,
        token_attr: info.token,
        "description": info.description,
        "generationTool": f"blockrc {__version__}",
        "generationDateAndTime": datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "variableNamingConvention": "structured",
    })


def _experiment(root: ET.Element, info: DescriptionInfo) -> None:
    ET.SubElement(root, "DefaultExperiment", startTime="0.0", stopTime=_fmt(info.stop_time),
                  tolerance=_fmt(info.tolerance), stepSize=_fmt(info.step_size))


def _fmi2(info: DescriptionInfo, variables: FmuVariables, deps: dict[int, list[int]]) -> bytes:
    root = _root(info, "guid")
    common = {"modelIdentifier": info.identifier, "canGetAndSetFMUstate": "true", "canSerializeFMUstate": "true",
              "providesDirectionalDerivative": "true"}
    if "me" in info.interfaces:
        root.set("numberOfEventIndicators", str(info.n_indicators))
        kinds = [ET.SubElement(root, "ModelExchange", common)]
    else:
        kinds = []
    if "cs" in info.interfaces:
        kinds.append(ET.SubElement(root, "CoSimulation", {
            **common, "canHandleVariableCommunicationStepSize": "true", "canInterpolateInputs": "true",
            "maxOutputDerivativeOrder": "1" if info.output_derivatives else "0"}))
    for kind in kinds:
        files = ET.SubElement(kind, "SourceFiles")
        for name in sources(2):
            ET.SubElement(files, "File", name=name)
    _units(root, variables)
    _log_categories(root)
    _experiment(root, info)
    mv = ET.SubElement(root, "ModelVariables")
    index = {}  # value reference -> 1-based ScalarVariable index
    for i, v in enumerate(variables.variables, start=1):
        index[v.value_reference] = i
        attrs = {"name": v.name, "valueReference": str(v.value_reference), "description": v.description,
                 "causality": v.causality, "variability": v.variability}
        if v.kind in ("parameter", "state"):
            attrs["initial"] = "exact"
        sv = ET.SubElement(mv, "ScalarVariable", attrs)
        real: dict[str, str] = {}
        if v.start is not None:
            real["start"] = _fmt(v.start[0])
        real.update(_quantity_attributes(v))
        if v.state_of is not None:  # the 1-based index of the state (states precede derivatives)
            real["derivative"] = str(index[v.state_of])
        ET.SubElement(sv, "Real", real)
    ms = ET.SubElement(root, "ModelStructure")

    def unknowns(tag: str, vrs: Sequence[int], with_deps: bool) -> None:
        if not vrs:
            return
        el = ET.SubElement(ms, tag)
        for vr in vrs:
            attrs = {"index": str(index[vr])}
            if with_deps:
                attrs["dependencies"] = " ".join(str(index[d]) for d in deps.get(vr, []))
            ET.SubElement(el, "Unknown", attrs)

    outputs = [v.value_reference for v in variables.of_kind("output")]
    derivs = [v.value_reference for v in variables.of_kind("derivative")]
    unknowns("Outputs", outputs, True)
    unknowns("Derivatives", derivs, True)
    unknowns("InitialUnknowns", outputs + derivs, False)
    return _bytes(root)


def _fmi3(info: DescriptionInfo, variables: FmuVariables, deps: dict[int, list[int]]) -> bytes:
    root = _root(info, "instantiationToken")
    common = {"modelIdentifier": info.identifier, "canGetAndSetFMUState": "true", "canSerializeFMUState": "true",
              "providesDirectionalDerivatives": "true", "providesAdjointDerivatives": "true"}
    if "me" in info.interfaces:
        me = dict(common)
        if info.n_indicators:  # the signs of the guards move on at every accepted step
            me["needsCompletedIntegratorStep"] = "true"
        ET.SubElement(root, "ModelExchange", me)
    if "cs" in info.interfaces:
        attrs = {**common, "canHandleVariableCommunicationStepSize": "true", "hasEventMode": "false"}
        if info.output_derivatives:
            attrs["maxOutputDerivativeOrder"] = "1"
        ET.SubElement(root, "CoSimulation", attrs)
    _units(root, variables)
    _log_categories(root)
    _experiment(root, info)
    mv = ET.SubElement(root, "ModelVariables")
    for v in variables.variables:
        attrs = {"name": v.name, "valueReference": str(v.value_reference), "description": v.description,
                 "causality": v.causality, "variability": v.variability}
        if v.kind in ("parameter", "state"):
            attrs["initial"] = "exact"
        if v.start is not None:
            attrs["start"] = " ".join(_fmt(x) for x in v.start)
        attrs.update(_quantity_attributes(v))
        if v.state_of is not None:
            attrs["derivative"] = str(v.state_of)
        el = ET.SubElement(mv, "Float64", attrs)
        for n in v.shape:
            ET.SubElement(el, "Dimension", start=str(n))
    ms = ET.SubElement(root, "ModelStructure")
    outputs = [v.value_reference for v in variables.of_kind("output")]
    derivs = [v.value_reference for v in variables.of_kind("derivative")]
    for vr in outputs:
        ET.SubElement(ms, "Output", valueReference=str(vr), dependencies=" ".join(map(str, deps.get(vr, []))))
    for vr in derivs:
        ET.SubElement(ms, "ContinuousStateDerivative", valueReference=str(vr),
                      dependencies=" ".join(map(str, deps.get(vr, []))))
    for vr in outputs + derivs:
        ET.SubElement(ms, "InitialUnknown", valueReference=str(vr))
    for v in variables.of_kind("indicator"):
        ET.SubElement(ms, "EventIndicator", valueReference=str(v.value_reference))
    return _bytes(root)


def build_description(identifier: str) -> bytes:
    """FMI 3 ``sources/buildDescription.xml``: ``fmu.c``, C99, this folder included."""
    root = ET.Element("fmiBuildDescription", fmiVersion="3.0")
    config = ET.SubElement(root, "BuildConfiguration", modelIdentifier=identifier)
    fileset = ET.SubElement(config, "SourceFileSet", language="C99")
    for name in sources(3):
        ET.SubElement(fileset, "SourceFile", name=name)
    ET.SubElement(fileset, "IncludeDirectory", name=".")
    return _bytes(root)


def _bytes(root: ET.Element) -> bytes:
    ET.indent(root, space="  ")
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="utf-8") + b"\n"


