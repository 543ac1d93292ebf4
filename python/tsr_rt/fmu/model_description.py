"""modelDescription.xml of the FMU (FMI 2.0 co-simulation), from :func:`variables`."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

from .. import __version__, schema
from ..scenario import Scenario
from .ports import guid
from .variables import Variable, variables

MODEL_IDENTIFIER = "tsr_rt"
# Units that have a display unit a GNC engineer reads (value in display = factor * value).
_DISPLAY = {"rad": ("deg", 180.0 / math.pi), "rad/s": ("deg/s", 180.0 / math.pi)}
# The binary's logger categories (cpp/fmu/fmu_instance.c).
_LOG_CATEGORIES = {"logStatusError": "every refusal, whatever loggingOn says",
                   "logStatusWarning": "warnings", "logInfo": "what the FMU did (with loggingOn)"}


def _num(v: float, kind: str) -> str:
    if kind == "Boolean":
        return "true" if v else "false"
    if kind == "Integer":
        return str(int(v))
    if math.isinf(v):
        return "INF" if v > 0 else "-INF"
    return repr(float(v))


def _variable(parent: ET.Element, v: Variable) -> None:
    sv = ET.SubElement(parent, "ScalarVariable", name=v.name, valueReference=str(v.vr), description=v.description,
                       causality=v.causality, variability=v.variability, initial="exact")
    if v.causality == "input":
        del sv.attrib["initial"]  # an input has no initial attribute; its start is required
    attrs = {}
    if v.type == "Real" and v.unit:
        attrs["unit"] = v.unit
    attrs["start"] = _num(v.start, v.type)
    if v.min is not None:
        attrs["min"] = _num(v.min, v.type)
    if v.max is not None:
        attrs["max"] = _num(v.max, v.type)
    ET.SubElement(sv, v.type, attrs)


def model_description(scenario: Scenario, duration: float = 200.0) -> str:
    """The XML text for ``scenario`` (its values are the start values; ``duration`` [s] the
    default experiment's stop time)."""
    vs = variables(scenario)
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "2.0", "modelName": MODEL_IDENTIFIER, "guid": guid(schema.layout_version()),
        "description": "SQP-RTI NMPC detumbling debris towed by a tethered space robot; one sample per "
                       "communication step of dT",
        "generationTool": f"tsr_rt {__version__}", "version": __version__,
        "variableNamingConvention": "structured", "numberOfEventIndicators": "0"})
    ET.SubElement(root, "CoSimulation", {
        "modelIdentifier": MODEL_IDENTIFIER, "needsExecutionTool": "false",
        "canHandleVariableCommunicationStepSize": "false", "canInterpolateInputs": "false",
        "maxOutputDerivativeOrder": "0", "canRunAsynchronuously": "false",
        "canBeInstantiatedOnlyOncePerProcess": "false", "canNotUseMemoryManagementFunctions": "false",
        "canGetAndSetFMUstate": "false", "canSerializeFMUstate": "false",
        "providesDirectionalDerivative": "false"})
    units = ET.SubElement(root, "UnitDefinitions")
    for name in sorted({v.unit for v in vs if v.type == "Real" and v.unit}):
        u = ET.SubElement(units, "Unit", name=name)
        if name in _DISPLAY:
            d, factor = _DISPLAY[name]
            ET.SubElement(u, "DisplayUnit", name=d, factor=repr(factor))
    cats = ET.SubElement(root, "LogCategories")
    for name, doc in _LOG_CATEGORIES.items():
        ET.SubElement(cats, "Category", name=name, description=doc)
    ET.SubElement(root, "DefaultExperiment", startTime="0.0", stopTime=repr(float(duration)),
                  stepSize=repr(float(scenario.dT)))
    mv = ET.SubElement(root, "ModelVariables")
    for v in vs:
        _variable(mv, v)
    ms = ET.SubElement(root, "ModelStructure")
    outs = ET.SubElement(ms, "Outputs")
    for index, v in enumerate(vs, start=1):
        if v.causality == "output":
            # A sample's control is held over the step: no output depends on an input of the
            # same instant (no direct feedthrough, no algebraic loop through the FMU).
            ET.SubElement(outs, "Unknown", index=str(index), dependencies="")
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def start_values(scenario: Scenario) -> str:
    """resources/start_values.txt: what the binary reads at fmi2Instantiate (cpp/fmu/)."""
    lines = [f"tsr_rt start values {guid(schema.layout_version())}"]
    for v in variables(scenario):
        lines.append(f"{v.vr} {_num(v.start, 'Real') if v.type == 'Real' else _num(v.start, 'Integer')} {v.name}")
    return "\n".join(lines) + "\n"
