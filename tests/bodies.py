"""Rigid bodies' inertias for the tests (create refuses any other J): principal moments from the
second moments of a mass, and the nearest body's inertia to a J that is none."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike


def moments_of(second: ArrayLike) -> np.ndarray:
    """Principal moments [kg m^2] of a mass whose second moments about its principal planes are
    `second` [kg m^2]: each moment the sum of the other two second moments, so the largest is
    at most the sum of the other two (equal for a flat plate)."""
    a = np.asarray(second, dtype=float)
    return np.array([a[1] + a[2], a[0] + a[2], a[0] + a[1]])


def nearest_body(J: ArrayLike) -> np.ndarray:
    """J (3 x 3, or its 9 entries row-major; symmetric) with its largest principal moment cut to
    0.99 of the sum of the other two, in J's own frame (3 x 3): for sets drawn before create
    refused inertias that break the triangle inequality, keeping their frame and scale."""
    w, V = np.linalg.eigh(np.reshape(np.asarray(J, dtype=float), (3, 3)))
    w[2] = min(w[2], 0.99 * (w[0] + w[1]))
    return V @ np.diag(w) @ V.T
