"""bench/paired.py's block protocol on controllers whose times are known (no timing here)."""

from __future__ import annotations

import numpy as np
import pytest

import tsr_rt
from bench import paired


def _fake(times: list[float], order: list[str], name: str):
    """A step that applies no control and reports the next of ``times`` (cycled)."""
    k = [0]

    def step(sig, w):
        order.append(name)
        t = times[k[0] % len(times)]
        k[0] += 1
        return np.zeros(4), t, 0
    return step


def test_blocks_alternate_and_ratios_are_of_block_medians() -> None:
    s = tsr_rt.Scenario.paper()
    order: list[str] = []
    # A's steps take 3 us then 5 us alternately (block median 4 us with an even block), B's 2 us.
    res = paired.paired_blocks(_fake([3e-6, 5e-6], order, "a"), _fake([2e-6], order, "b"), s,
                               np.zeros(3), np.radians([3.0, 0.0, 0.0]), block=4, pairs=6)
    r = res["ratio"]
    assert (r["median"], r["p10"], r["p90"], r["n"]) == (pytest.approx(2.0), pytest.approx(2.0), pytest.approx(2.0), 6)
    assert res["ratio_max"] == pytest.approx(2.5) and res["ratio_p99"] == pytest.approx(2.5)
    blocks = ["".join(order[i:i + 4]) for i in range(0, len(order), 4)]
    assert blocks == ["aaaa", "bbbb", "bbbb", "aaaa"] * 3  # A B, B A, ...
    # Both loops start from the same state and see the same (zero-control) plant: equal costs.
    assert res["a_cost"] == res["b_cost"] > 0.0


def test_each_controller_drives_its_own_plant() -> None:
    """A's control changes A's trajectory and cost only."""
    s = tsr_rt.Scenario.paper()

    def push(sig, w):
        return np.array([0.0, 15.0, 0.0, 0.0]), 1e-6, 0
    res = paired.paired_blocks(push, _fake([1e-6], [], "b"), s, np.zeros(3), np.zeros(3), block=5, pairs=4)
    zero = paired.solo(_fake([1e-6], [], "z"), s, np.zeros(3), np.zeros(3), 20)
    assert res["b_cost"] == zero["cost"]
    assert res["a_cost"] != res["b_cost"]
