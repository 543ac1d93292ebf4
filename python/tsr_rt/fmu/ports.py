"""The FMU's inputs and outputs: the one table of them, beside the parameter schema.

``python -m codegen`` writes their value references into ``cpp/generated/tsr_rt_fmu_ports.h``
for the FMI layer in C, and :mod:`tsr_rt.fmu.model_description` declares them in
``modelDescription.xml``. Every schema parameter is an FMI parameter as well, numbered 0, 1, ...
element by element in the schema's order (row-major), so a new schema field needs no edit here.

Pure data (no numpy, no compiled extension): codegen reads it from a source tree by path.
"""

from __future__ import annotations

from dataclasses import dataclass

# The ports' value references start here, above any parameter's.
PORT_BASE = 1 << 16


@dataclass(frozen=True)
class Port:
    """One input or output; ``size`` elements named ``name[1]``.. (``name`` alone if 1).

    type: the FMI type, "Real", "Integer" or "Boolean".
    units: the unit of each element (one entry: all elements), "" for none.
    start: the value of each element before the first sample, or the name of the parameter
        whose value it takes (the scenario's, written into the FMU).
    macro: the C name of its first value reference, TSR_RT_FMU_VR_<macro>.
    """

    name: str
    type: str
    causality: str
    size: int
    units: tuple[str, ...]
    doc: str
    start: tuple[float, ...] | str
    macro: str

    def unit(self, i: int) -> str:
        return self.units[i] if len(self.units) > 1 else self.units[0]


PORTS: tuple[Port, ...] = (
    Port("sigma", "Real", "input", 3, ("",),
         "measured attitude, MRP LVLH -> body (any |sigma|: the shadow set is handled)",
         (0.0, 0.0, 0.0), "SIGMA"),
    Port("omega", "Real", "input", 3, ("rad/s",), "measured body rate relative to LVLH, body frame",
         (0.0, 0.0, 0.0), "OMEGA"),
    Port("tension", "Real", "input", 3, ("N",),
         "measured tether tension, LVLH; a change of it moves the equilibrium (follow_tension). "
         "Until it is first set it is the parameter T", "T", "TENSION"),
    Port("valid", "Boolean", "input", 1, ("",),
         "navigation valid this sample; false: no measurement, the controller flies its own "
         "prediction (status 6) for up to max_predicted_samples in a row, then returns its safe "
         "control (status 7)", (1.0,), "VALID"),
    Port("u", "Real", "output", 4, ("m", "N m", "N m", "N m"),
         "control to apply until the next sample: [dl (TM length change), tau_x, tau_y, tau_z], "
         "always within the bounds", (0.0, 0.0, 0.0, 0.0), "U"),
    Port("status", "Integer", "output", 1, ("",),
         "tsr_rt_status of the sample (0 the QP's optimum, 1-7 as tsr_rt.h says); -1 before the "
         "first sample", (-1.0,), "STATUS"),
    Port("qp_iterations", "Integer", "output", 1, ("",), "QP iterations of the sample", (0.0,),
         "QP_ITERATIONS"),
    Port("prepare_time", "Real", "output", 1, ("s",),
         "time of the last preparation (linearise and condense, between samples)", (0.0,),
         "PREPARE_TIME"),
    Port("feedback_time", "Real", "output", 1, ("s",), "time of the sample's feedback (the QP)",
         (0.0,), "FEEDBACK_TIME"),
    Port("sigma_eq_in_use", "Real", "output", 3, ("",),
         "the equilibrium the controller regulates to, MRP LVLH -> body", "sigma_eq",
         "SIGMA_EQ_IN_USE"),
)


def value_references() -> dict[str, int]:
    """The first value reference of each port, by name."""
    out, vr = {}, PORT_BASE
    for p in PORTS:
        out[p.name] = vr
        vr += p.size
    return out


def guid(layout_version: int) -> str:
    """The FMU's GUID: the binary accepts a modelDescription.xml of the same parameter layout
    and ports only. ``layout_version`` is schema.layout_version()."""
    h = 0x811C9DC5  # FNV-1a over the ports, as the schema fingerprints its fields
    text = ";".join(f"{p.name}:{p.type}:{p.causality}:{p.size}" for p in PORTS)
    for byte in text.encode():
        h = ((h ^ byte) * 0x01000193) & 0xFFFFFFFF
    return f"{{tsr_rt-fmi2-{layout_version:08x}-{h:08x}}}"
