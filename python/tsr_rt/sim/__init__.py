"""The simulator: the independently integrated debris (``plant``), the closed loop
(``simulate``) and the tether tension it follows (``tension``: profiles T(t))."""

from .plant import Plant
from .simulate import Measurement, SimResult, simulate
from .tension import TensionProfile, TensionProfileError

__all__ = ["Measurement", "Plant", "SimResult", "TensionProfile", "TensionProfileError", "simulate"]
