"""tsr_rt: real-time NMPC detumbling of debris towed by a tethered space robot."""

from ._core import __version__

__all__ = ["__version__"]
