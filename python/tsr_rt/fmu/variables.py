"""Every FMI variable of the FMU for one scenario: the schema's parameters element by element
(value references 0, 1, ... in the schema's order, as the binary numbers them from
``TSR_RT_PARAMS_C_FIELDS``) and the ports of :mod:`tsr_rt.fmu.ports`, with the scenario's
values as their start values. modelDescription.xml and resources/start_values.txt are both
written from this one list."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import schema
from ..core_params import to_params
from ..scenario import Scenario
from .ports import PORTS, value_references

_FMI_TYPE = {"real": "Real", "int": "Integer", "bool": "Boolean"}


@dataclass(frozen=True)
class Variable:
    """One FMI ScalarVariable; min/max None for none, unit "" for none."""

    name: str
    vr: int
    type: str            # "Real", "Integer", "Boolean"
    causality: str       # "parameter", "input", "output"
    variability: str     # "fixed", "continuous", "discrete"
    start: float
    unit: str
    description: str
    min: float | None = None
    max: float | None = None


def element_names(name: str, shape: tuple[int, ...]) -> list[str]:
    """FMI structured names, 1-based and row-major: ``x``, ``x[i]`` or ``x[r,c]``."""
    if not shape:
        return [name]
    if len(shape) == 1:
        return [f"{name}[{i + 1}]" for i in range(shape[0])]
    rows, cols = shape
    return [f"{name}[{r + 1},{c + 1}]" for r in range(rows) for c in range(cols)]


def _bounds(p: schema.Param) -> tuple[float | None, float | None]:
    upper = schema.LIMITS[p.upper_limit] if p.upper_limit else p.upper
    return p.lower, upper


def _param_doc(p: schema.Param) -> str:
    extra = []
    if p.lower is not None and p.lower_open:
        extra.append(f"> {p.lower:g}")
    if p.matrix:
        extra.append({"spd": "symmetric positive definite", "psd": "symmetric positive semidefinite",
                      "inertia": "a rigid body's inertia"}[p.matrix])
    return p.doc + (f" ({', '.join(extra)})" if extra else "")


def variables(scenario: Scenario) -> list[Variable]:
    """The FMU's variables for ``scenario``, parameters first, in value-reference order."""
    params = to_params(scenario)  # the computed equilibrium stands in for sigma_eq None
    values = {p.name: np.asarray(getattr(params, p.name), dtype=float).ravel() for p in schema.PARAMS}
    out: list[Variable] = []
    vr = 0
    for p in schema.PARAMS:
        lo, hi = _bounds(p)
        variability = "fixed"
        for name, v in zip(element_names(p.name, p.shape), values[p.name]):
            out.append(Variable(name, vr, _FMI_TYPE[p.kind], "parameter", variability, float(v), p.unit,
                                _param_doc(p), None if p.kind == "bool" else lo,
                                None if p.kind == "bool" else hi))
            vr += 1
    first = value_references()
    for port in PORTS:
        starts = (values[port.start] if isinstance(port.start, str) else np.asarray(port.start, dtype=float))
        variability = "continuous" if port.type == "Real" and port.causality == "input" else "discrete"
        shape = (port.size,) if port.size > 1 else ()
        for i, (name, v) in enumerate(zip(element_names(port.name, shape), starts)):
            out.append(Variable(name, first[port.name] + i, port.type, port.causality, variability, float(v),
                                port.unit(i), port.doc))
    return out
