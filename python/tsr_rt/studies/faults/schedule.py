"""The fault of one case: its kind and when and how it strikes, drawn from the case's seed.

One fault a case, the kinds in turn (case i has kind KINDS[i % len(KINDS)]), so that every
kind gets the same number of cases and each result says which fault it had."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

#: The fault kinds (docs/faults.md), in the order the cases cycle through them.
KINDS = ("thruster_lost", "thruster_derated", "tm_stuck", "nav_outage", "tension_dropout", "slack", "snap",
         "reset_restore", "reset_cold")

# Ranges of the draw (the issue's): when the fault strikes [s], FDIR's detection delay
# [samples], how long a TM sticks [s], a navigation outage [samples], a tension-sensor dropout
# and a slack interval [s], the derated fraction of a thruster axis' bounds.
ONSET_S = (5.0, 60.0)
DETECTION_SAMPLES = (0, 5)
TM_STUCK_S = (0.0, 60.0)
NAV_OUTAGE_SAMPLES = (1, 20)
DROPOUT_S = (1.0, 10.0)
SLACK_S = (1.0, 10.0)
DERATED = (0.1, 0.5)


@dataclass(frozen=True)
class Fault:
    """kind: one of KINDS. onset: the sample it strikes at; length: how many samples it lasts
    (0: for good); detection: samples until the caller reconfigures the controller (actuator
    faults); axis: the thruster axis (0 x, 1 y, 2 z); factor: the derated fraction."""

    kind: str
    onset: int
    length: int = 0
    detection: int = 0
    axis: int = 0
    factor: float = 1.0

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    def active(self, k: int) -> bool:
        """The fault acts on sample k (from its onset, for its length or for good)."""
        return k >= self.onset and (self.length == 0 or k < self.onset + self.length)


def draw_fault(seed: int, index: int, dT: float) -> Fault:
    """The fault of case ``index`` of a campaign with ``seed`` (its own stream: the Monte
    Carlo draw of the same case is untouched)."""
    rng = np.random.default_rng([int(seed), int(index), 0xFA17])
    kind = KINDS[index % len(KINDS)]
    onset = int(round(rng.uniform(*ONSET_S) / dT))
    detection = int(rng.integers(DETECTION_SAMPLES[0], DETECTION_SAMPLES[1] + 1))
    axis = int(rng.integers(0, 3))
    if kind == "tm_stuck":
        return Fault(kind, onset, max(1, int(round(rng.uniform(*TM_STUCK_S) / dT))), detection)
    if kind == "nav_outage":
        return Fault(kind, onset, int(rng.integers(NAV_OUTAGE_SAMPLES[0], NAV_OUTAGE_SAMPLES[1] + 1)))
    if kind == "tension_dropout":
        return Fault(kind, onset, int(round(rng.uniform(*DROPOUT_S) / dT)))
    if kind == "slack":
        return Fault(kind, onset, int(round(rng.uniform(*SLACK_S) / dT)))
    if kind == "thruster_derated":
        return Fault(kind, onset, 0, detection, axis, float(rng.uniform(*DERATED)))
    if kind == "thruster_lost":
        return Fault(kind, onset, 0, detection, axis, 0.0)
    return Fault(kind, onset)  # snap, reset_restore, reset_cold: at the onset, once or for good
