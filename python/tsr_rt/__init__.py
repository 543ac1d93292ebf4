"""tsr_rt: real-time NMPC detumbling of debris towed by a tethered space robot."""

from ._core import __version__
from .controller import Controller, StepInfo
from .equilibria import equilibrium
from .scenario import Scenario
from .sim import SimResult, simulate

__all__ = ["Controller", "Scenario", "SimResult", "StepInfo", "equilibrium", "simulate", "__version__",
           # the public modules (also what the API reference, pdoc, documents)
           "scenario", "schema", "controller", "equilibria", "rotations", "metrics", "sim", "studies",
           "baselines", "plots", "outputs", "progress", "cli", "cli_args"]
