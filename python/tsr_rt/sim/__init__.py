"""The simulator: the independently integrated debris (``plant``: the numpy reference;
``make_plant``: the C++ plant by default), the closed loop (``simulate``) and the tether
tension it follows (``tension``: profiles T(t))."""

from .plant import Plant
from .simulate import Measurement, SimResult, make_plant, simulate
from ..tension_profile import TensionProfile, TensionProfileError

__all__ = ["Measurement", "Plant", "SimResult", "TensionProfile", "TensionProfileError", "make_plant", "simulate"]
