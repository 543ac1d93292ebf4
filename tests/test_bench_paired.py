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
    # A's blocks of three take 1, 1 and 10 us (median 1, mean 4), B's steps 2 us: a ratio of block
    # medians is 0.5, one of block means would be 2.
    res = paired.paired_blocks(_fake([1e-6, 1e-6, 10e-6], order, "a"), _fake([2e-6], order, "b"), s,
                               np.zeros(3), np.radians([3.0, 0.0, 0.0]), block=3, pairs=6)
    r = res["ratio"]
    assert (r["median"], r["p10"], r["p90"], r["n"]) == (pytest.approx(0.5), pytest.approx(0.5), pytest.approx(0.5), 6)
    assert res["ratio_max"] == pytest.approx(5.0) and res["ratio_p99"] == pytest.approx(5.0)
    blocks = ["".join(order[i:i + 3]) for i in range(0, len(order), 3)]
    assert blocks == ["aaa", "bbb", "bbb", "aaa"] * 3  # A B, B A, ...
    # Both loops start from the same state and see the same (zero-control) plant: equal costs.
    assert res["a_cost"] == res["b_cost"] > 0.0


def test_each_controller_drives_its_own_plant() -> None:
    """A's control moves the states A is given, and only those: B sees the uncontrolled plant."""
    s = tsr_rt.Scenario.paper()
    seen: dict[str, list[np.ndarray]] = {"a": [], "b": [], "z": []}

    def recording(name, u):
        def step(sig, w):
            seen[name].append(np.array(w, float))
            return np.array(u, float), 1e-6, 0
        return step
    push, zero = [0.0, 15.0, 0.0, 0.0], [0.0] * 4
    res = paired.paired_blocks(recording("a", push), recording("b", zero), s, np.zeros(3), np.zeros(3),
                               block=5, pairs=4)
    alone = paired.solo(recording("z", zero), s, np.zeros(3), np.zeros(3), 20)
    assert np.array_equal(np.array(seen["b"]), np.array(seen["z"])) and res["b_cost"] == alone["cost"]
    # The thrust about x spins A's body up about x; B's rate stays where the free plant takes it.
    assert seen["a"][-1][0] - seen["b"][-1][0] > 1e-3
