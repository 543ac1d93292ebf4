"""Layout of the runtime parameter vector ``p`` shared by the generated C, C++ and Python.

This list is the single source of truth: codegen writes it into ``tsr_model_layout.h`` and
the Python package reads it back from the compiled extension.
"""

# (name, size) in order. J is stored as its 6 unique entries because it is symmetric.
PARAMS: list[tuple[str, int]] = [
    ("J", 6),          # Jxx, Jyy, Jzz, Jxy, Jxz, Jyz  [kg m^2]
    ("C", 3),          # capture point in body frame [m]
    ("alpha", 1),      # TM axis angle [rad]
    ("beta", 1),       # TM axis angle [rad]
    ("l0", 1),         # initial TM length |CN0| [m]
    ("T", 3),          # tension vector in LVLH [N]
    ("sigma_eq", 3),   # equilibrium attitude, MRP LVLH->body
    ("dT", 1),         # MPC sample time [s]
    ("m", 1),          # RK4 substeps per sample (integer-valued); substep h = dT/m
]

NX = 6
NU = 4


def offsets() -> dict[str, tuple[int, int]]:
    """Map each parameter name to (offset, size) in ``p``."""
    out: dict[str, tuple[int, int]] = {}
    k = 0
    for name, size in PARAMS:
        out[name] = (k, size)
        k += size
    return out


NP = sum(size for _, size in PARAMS)
