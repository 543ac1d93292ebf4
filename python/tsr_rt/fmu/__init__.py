"""The controller as an FMI 2.0 co-simulation FMU, for Simulink, Dymola, OpenModelica or FMPy.

``python -m tsr_rt.fmu build [--scenario PRESET|FILE] --out tsr_rt.fmu`` writes it. Every
schema parameter is an FMI parameter (start: the scenario's value); the inputs are the
measured ``sigma``, ``omega``, ``tension`` and ``valid``, the outputs ``u``, ``status``,
``qp_iterations``, the step times and ``sigma_eq_in_use`` (:mod:`tsr_rt.fmu.ports`). One
communication step is one sample of dT: the outputs after ``fmi2DoStep(t, dT)`` are the
control computed from the inputs set at t, to hold over [t, t + dT] (docs/fmu.md).
"""

from .model_description import model_description, start_values
from .package import build_fmu

__all__ = ["build_fmu", "model_description", "start_values"]
