"""The tsr_rt_params fields of a Scenario as the C API's test marshalling takes them (a dict,
matrices row-major), read from the Scenario attribute by attribute under the schema's names:
every field the schema has, none listed by hand, and not through
tsr_rt.core_params.to_params, so that a mistake in either shows."""

from __future__ import annotations

import numpy as np

from tsr_rt import Scenario
from tsr_rt.schema import PARAMS


def c_fields(s: Scenario) -> dict:
    """Every schema field of s; sigma_eq is the scenario's equilibrium (computed or given)."""
    out: dict = {}
    for spec in PARAMS:
        value = s.equilibrium_mrp() if spec.name == "sigma_eq" else getattr(s, spec.name)
        if spec.shape:
            out[spec.name] = np.asarray(value, dtype=float).ravel().tolist()
        elif spec.kind == "real":
            out[spec.name] = float(value)
        else:  # int, and bool as C's int 0/1
            out[spec.name] = int(value)
    return out
