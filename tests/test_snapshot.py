"""Snapshot and restore (Controller.snapshot/restore, tsr_rt_snapshot/tsr_rt_restore): a
controller restored from a snapshot gives the uninterrupted one's controls bit for bit, and a
bad snapshot is refused with nothing changed.

References: the uninterrupted controller itself (bit-identical controls), zlib's CRC-32 for the
trailer, and a twin controller left alone for "nothing changed"."""

from __future__ import annotations

import dataclasses
import struct
import zlib

import numpy as np
import pytest

import tsr_rt
from tsr_rt.sim.simulate import make_plant

HEADER = 56  # magic 8, library 16, format, layout, params, object bytes (u32), buffers, address (u64)


def measurements(s: tsr_rt.Scenario, K: int, seed: int = 3) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """K measurements of a closed loop on the C++ plant (a reference controller flies it),
    with navigation noise and a tension that turns, so every part of the state is used."""
    rng = np.random.default_rng(seed)
    c = tsr_rt.Controller(s)
    plant = make_plant(s, 20)
    sigma, omega = np.zeros(3), np.array([0.03, -0.02, 0.025])
    out = []
    for k in range(K):
        T = np.asarray(s.T, float) + (np.array([6.0, 0.0, -4.0]) if k >= K // 3 else 0.0)
        m = (sigma + 1e-4 * rng.standard_normal(3), omega + 1e-4 * rng.standard_normal(3), T)
        out.append(m)
        u, _ = c.step(*m[:2], tension=m[2])
        sigma, omega = plant.advance(sigma, omega, u, None)
    return out


SCENARIOS = {
    "paper dense": tsr_rt.Scenario.paper(),
    "recommended stagewise": tsr_rt.Scenario.recommended(),
    "recommended dense": dataclasses.replace(tsr_rt.Scenario.recommended(), qp_path=1),
    "adaptive": dataclasses.replace(tsr_rt.Scenario.recommended(), adaptive=True, adapt_window=3),
    "set tracking": dataclasses.replace(tsr_rt.Scenario.recommended(), track_equilibrium_set=True,
                                        set_twist_weight=0.1),
}


@pytest.mark.parametrize("name", sorted(SCENARIOS))
@pytest.mark.parametrize("between", [False, True], ids=["after prepare", "between feedback and prepare"])
def test_a_restored_controller_gives_the_uninterrupted_controls_bit_for_bit(name, between) -> None:
    s = SCENARIOS[name]
    ms = measurements(s, 260)
    ref, a = tsr_rt.Controller(s), tsr_rt.Controller(s)
    for m in ms[:120]:
        ref.step(m[0], m[1], tension=m[2])
        a.step(m[0], m[1], tension=m[2])
    a.set_bounds(*_derated(s))  # run-time state beyond the parameters
    ref.set_bounds(*_derated(s))
    if between:
        ref.feedback(ms[120][0], ms[120][1], tension=ms[120][2])
        a.feedback(ms[120][0], ms[120][1], tension=ms[120][2])
    snap = a.snapshot()
    # The instance it came from goes on elsewhere: if the restored one still read its buffers,
    # it would show.
    for m in ms[::-1][:40]:
        a.step(m[0] * 0.5, m[1] * -1.0)
    b = tsr_rt.Controller(s)
    b.restore(snap)
    if between:
        ref.prepare()
        b.prepare()
    for k, m in enumerate(ms[121:], start=121):
        u_ref, i_ref = ref.step(m[0], m[1], tension=m[2])
        u_b, i_b = b.step(m[0], m[1], tension=m[2])
        assert np.array_equal(u_ref, u_b) and i_ref.status == i_b.status, k
        assert np.array_equal(ref.sigma_eq, b.sigma_eq), k
    assert np.array_equal(ref.inertia_estimate, b.inertia_estimate)


def _derated(s: tsr_rt.Scenario) -> tuple[np.ndarray, np.ndarray]:
    lo, hi = s.u_min.copy(), s.u_max.copy()
    lo[3], hi[3] = 0.5 * lo[3], 0.5 * hi[3]
    return lo, hi


def test_the_trailer_is_zlibs_crc32_and_the_header_says_what_it_is() -> None:
    c = tsr_rt.Controller(tsr_rt.Scenario.paper())
    snap = c.snapshot()
    assert struct.unpack("<I", snap[-4:])[0] == zlib.crc32(snap[:-4])
    assert snap[:8] == b"TSRSNAP\0" and snap[8:24].rstrip(b"\0").decode() == tsr_rt.__version__
    layout = struct.unpack("<I", snap[28:32])[0]
    assert layout == tsr_rt.schema.layout_version()
    assert len(snap) == HEADER + struct.unpack("<I", snap[36:40])[0] + struct.unpack("<Q", snap[40:48])[0] + 4


def _recrc(b: bytearray) -> bytes:
    b[-4:] = struct.pack("<I", zlib.crc32(bytes(b[:-4])))
    return bytes(b)


def _bad_snapshots(snap: bytes) -> dict[str, tuple[bytes, str]]:
    flipped = bytearray(snap)
    flipped[len(snap) // 2] ^= 0x10
    version = bytearray(snap)
    version[24] += 1  # the format version, with a valid CRC
    library = bytearray(snap)
    library[8:24] = b"9.9.9".ljust(16, b"\0")
    layout = bytearray(snap)
    layout[28] ^= 0xFF
    return {
        "truncated": (snap[:-1], "bytes, this instance's have"),
        "empty": (b"", "truncated"),
        "not a snapshot": (b"x" * len(snap), "no magic"),
        "a flipped bit": (bytes(flipped), "CRC-32"),
        "another format": (_recrc(version), "snapshot format 2"),
        "another library": (_recrc(library), "snapshot of tsr_rt 9.9.9"),
        "another layout": (_recrc(layout), "parameter layout"),
    }


@pytest.mark.parametrize("case", ["truncated", "empty", "not a snapshot", "a flipped bit", "another format",
                                  "another library", "another layout", "other parameters", "another horizon"])
def test_a_bad_snapshot_is_refused_with_a_message_and_changes_nothing(case) -> None:
    s = tsr_rt.Scenario.recommended()
    ms = measurements(s, 80)
    src = tsr_rt.Controller(s)
    for m in ms[:40]:
        src.step(m[0], m[1], tension=m[2])
    if case == "other parameters":
        other = tsr_rt.Controller(dataclasses.replace(s, R_l=6.0))  # same sizes, other values
        data, needle = other.snapshot(), "other parameters"
    elif case == "another horizon":
        data, needle = tsr_rt.Controller(dataclasses.replace(s, N=11)).snapshot(), "this instance's have"
    else:
        data, needle = _bad_snapshots(src.snapshot())[case]
    a, b = tsr_rt.Controller(s), tsr_rt.Controller(s)
    for m in ms[:20]:
        a.step(m[0], m[1], tension=m[2])
        b.step(m[0], m[1], tension=m[2])
    with pytest.raises(ValueError, match="restore: ") as e:
        b.restore(data)
    assert needle in str(e.value), str(e.value)
    for m in ms[20:]:
        assert np.array_equal(a.step(m[0], m[1], tension=m[2])[0], b.step(m[0], m[1], tension=m[2])[0])


@pytest.mark.campaign
def test_every_single_bit_flip_of_a_snapshot_is_refused() -> None:
    s = tsr_rt.Scenario.paper()
    c = tsr_rt.Controller(s)
    for m in measurements(s, 30):
        c.step(m[0], m[1], tension=m[2])
    snap = bytearray(c.snapshot())
    target = tsr_rt.Controller(s)
    before = target.snapshot()
    for i in range(len(snap)):
        for bit in range(8):
            snap[i] ^= 1 << bit
            with pytest.raises(ValueError):
                target.restore(bytes(snap))
            snap[i] ^= 1 << bit
    assert target.snapshot() == before  # nothing ever changed
