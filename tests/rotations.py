"""Test-side rotation helpers, written from NOTES.md independently of tsr_rt.mrp."""

from __future__ import annotations

import numpy as np


def R1(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, s], [0, -s, c]], float)


def R2(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, -s], [0, 1, 0], [s, 0, c]], float)


def R3(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, s, 0], [-s, c, 0], [0, 0, 1]], float)


def unit(rng):
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)
