"""The campaign tier's size knob (see conftest.py): TSR_RT_CAMPAIGN_SIZE multiplies every
campaign's size (random steps, hypothesis examples, fuzzing seconds, C++ long cases)."""

from __future__ import annotations

import math
import os

import pytest


def campaign_size() -> float:
    """TSR_RT_CAMPAIGN_SIZE as a positive finite multiplier (default 1)."""
    raw = os.environ.get("TSR_RT_CAMPAIGN_SIZE", "1")
    try:
        size = float(raw)
    except ValueError:
        size = math.nan
    if not (math.isfinite(size) and size > 0):
        raise pytest.UsageError(f"TSR_RT_CAMPAIGN_SIZE must be a positive number, got {raw!r}")
    return size


def sized(base: int) -> int:
    """A campaign's count: base x TSR_RT_CAMPAIGN_SIZE, at least 1."""
    return max(1, round(base * campaign_size()))


def tiers(quick: int, campaign: int) -> list:
    """Parameters for a test that runs in both tiers: `quick` in the default tier, and
    sized(campaign) under the campaign marker."""
    return [pytest.param(quick, id="quick"),
            pytest.param(sized(campaign), id="campaign", marks=pytest.mark.campaign)]
