"""TM geometry: the TM axis and the lever arm BN0 of the tension torque (Eq. 1)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


def tm_axis(alpha: float, beta: float) -> NDArray[np.float64]:
    """Unit TM axis a = [cos b sin a, cos b cos a, sin b] (body frame); Delta-l moves along it."""
    return np.array([np.cos(beta) * np.sin(alpha), np.cos(beta) * np.cos(alpha), np.sin(beta)])


def lever_arm(C: ArrayLike, alpha: float, beta: float, l0: float) -> NDArray[np.float64]:
    """BN0 = C + l0 a: from the debris CoM to the tether attachment point at Delta-l = 0."""
    return np.asarray(C, dtype=float) + l0 * tm_axis(alpha, beta)

