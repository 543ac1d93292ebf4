"""The C API (tsr_rt.h), driven through _testing.CApiController, against the Python binding."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import tsr_rt
from tsr_rt import _core, _testing, schema
from tsr_rt.sim.plant import Plant

from c_fields import c_fields


@pytest.mark.parametrize("variant", [
    {},
    {"N": 5, "terminal_weight": 3.0},
    {"N": 10, "S_l": 5.0, "S_tau": np.eye(3) * 0.01, "terminal_riccati": True, "stage_from_one": True,
     "dl_rate_max": 0.05},
    {"J": np.array([[1500.0, 30.0, -20.0], [30.0, 2000.0, 10.0], [-20.0, 10.0, 3000.0]]), "sigma_eq": None},
])
def test_c_api_matches_python_binding(variant: dict) -> None:
    s = dataclasses.replace(tsr_rt.Scenario.paper(), **variant)
    py_ctrl = tsr_rt.Controller(s)
    c_ctrl = _testing.CApiController(c_fields(s))
    plant = Plant(s)
    sig, w = np.zeros(3), np.array([0.02, -0.03, 0.05])
    worst = 0.0
    for _ in range(300):
        u_py, info = py_ctrl.step(sig, w)
        u_c, status = c_ctrl.step(sig, w)
        assert status == info.status == 0
        worst = max(worst, float(np.abs(u_py - u_c).max()))
        sig, w = plant.advance(sig, w, u_py)
    print(f"max |u_C - u_Python| over 300 steps: {worst:.3e}")
    assert worst <= 1e-12


def test_c_api_paper_defaults_are_the_paper_scenario() -> None:
    """tsr_rt_params_init() (C++ Params{}) against Scenario.paper(): identical controls."""
    s = tsr_rt.Scenario.paper()
    py_ctrl, c_ctrl = tsr_rt.Controller(s), _testing.CApiController()
    plant = Plant(s)
    sig, w = np.zeros(3), np.zeros(3)
    for _ in range(100):
        u_py, _ = py_ctrl.step(sig, w)
        u_c, _ = c_ctrl.step(sig, w)
        assert np.abs(u_py - u_c).max() <= 1e-12
        sig, w = plant.advance(sig, w, u_py)


@pytest.mark.parametrize("field, value, words", [
    ("N", 0, "N must be"), ("N", 101, "N must be"), ("l0", -1.0, "l0"),
    ("J", [1.0, 0, 0, 0, -1.0, 0, 0, 0, 1.0], "positive definite"),
    ("tau_min", [20.0, -15.0, -15.0], "u_min"), ("dT", 0.0, "dT"), ("m", 0, "m"),
])
def test_c_api_rejects_bad_params_with_a_message(field: str, value, words: str) -> None:
    with pytest.raises(ValueError, match="invalid parameters.*" + words):
        _testing.CApiController({field: value})


def test_c_api_bad_measurement_is_safe() -> None:
    c = _testing.CApiController()
    u, status = c.step(np.array([np.nan, 0.0, 0.0]), np.zeros(3))
    assert status == 4  # TSR_RT_INVALID_MEASUREMENT
    assert np.all(np.isfinite(u)) and u[0] == 0.0 and np.all(u[1:] == 0.0)
    u, status = c.step(np.zeros(3), np.zeros(3))
    assert status == 0 and np.all(np.isfinite(u))


# --------------------------------------------------------------------------------------
# caller-owned memory: tsr_rt_memsize and tsr_rt_create_in
# --------------------------------------------------------------------------------------
VARIANTS = [
    {},
    {"N": 10, "S_l": 5.0, "S_tau": np.eye(3) * 0.01, "terminal_riccati": True, "stage_from_one": True,
     "dl_rate_max": 0.05},
    {"N": 50},
]


@pytest.mark.parametrize("variant", VARIANTS, ids=["paper", "N10-options", "N50"])
def test_create_in_caller_buffer_matches_create(variant: dict) -> None:
    """An instance laid out in a caller's buffer steps exactly like one from tsr_rt_create, and
    both report tsr_rt_footprint == tsr_rt_memsize."""
    s = dataclasses.replace(tsr_rt.Scenario.paper(), **variant)
    fields = c_fields(s)
    need = _testing.capi_memsize(fields)
    heap, caller = _testing.CApiController(fields), _testing.CApiController(fields, caller_buffer=True)
    assert caller.in_caller_buffer and not heap.in_caller_buffer
    assert heap.footprint == caller.footprint == need > 0
    plant = Plant(s)
    sig, w = np.zeros(3), np.array([0.02, -0.03, 0.05])
    for _ in range(100 if s.N < 50 else 20):
        u_h, st_h = heap.step(sig, w)
        u_c, st_c = caller.step(sig, w)
        assert st_h == st_c == 0
        np.testing.assert_array_equal(u_h, u_c)
        sig, w = plant.advance(sig, w, u_h)


def test_memsize_is_zero_for_invalid_params_and_grows_with_N() -> None:
    for bad in ({"N": 0}, {"N": 101}, {"l0": -1.0}, {"dT": 0.0}, {"m": 0}, {"tau_min": [20.0, -15.0, -15.0]},
                {"J": [1.0, 0, 0, 0, -1.0, 0, 0, 0, 1.0]}, {"T": [0.0, 0.0, 0.0]}):
        assert _testing.capi_memsize(bad) == 0, bad
    # It grows with N on each QP path; the auto path lays out the dense one below
    # STAGEWISE_FROM_N and the stagewise one from it, whose memory is linear in N.
    switch = schema.STAGEWISE_FROM_N
    for path in (1, 2):
        sizes = [_testing.capi_memsize({"N": N, "qp_path": path}) for N in range(1, schema.MAX_HORIZON + 1)]
        assert all(b > a for a, b in zip(sizes, sizes[1:])), path
        assert all(n % 8 == 0 for n in sizes)
    for N in range(1, schema.MAX_HORIZON + 1):
        assert _testing.capi_memsize({"N": N}) == _testing.capi_memsize({"N": N, "qp_path": 1 if N < switch else 2}), N
    stage = [_testing.capi_memsize({"N": N}) for N in (50, 100)]
    assert stage[1] < 2.1 * stage[0]  # linear, not quadratic
    assert _testing.capi_memsize({"N": 50, "qp_path": 1}) > 5 * stage[0]  # the dense one is not
    # The speed-limit rows add, on the dense path, a (N x 4N) matrix and two N vectors of
    # doubles; on the stagewise path the two vectors only.
    for N in (1, 7, 30):
        plain = _testing.capi_memsize({"N": N, "qp_path": 1, "dl_rate_max": float("inf")})
        assert _testing.capi_memsize({"N": N, "qp_path": 1, "dl_rate_max": 0.1}) - plain == 8 * (4 * N * N + 2 * N)
    for N in (1, switch, 50, schema.MAX_HORIZON):
        plain = _testing.capi_memsize({"N": N, "qp_path": 2, "dl_rate_max": float("inf")})
        assert _testing.capi_memsize({"N": N, "qp_path": 2, "dl_rate_max": 0.1}) - plain == 8 * 2 * N


def test_memory_bytes_is_truthful() -> None:
    """Controller.memory_bytes (C++ Controller(cfg), its own heap block) and tsr_rt_memsize
    (the C instance) differ by a constant: the wrapper object, nothing that depends on N."""
    diffs = {tsr_rt.Controller(dataclasses.replace(tsr_rt.Scenario.paper(), N=N)).memory_bytes
             - _testing.capi_memsize({"N": N}) for N in (1, 2, 10, 33, 50, 100)}
    assert len(diffs) == 1 and abs(diffs.pop()) <= 64


@pytest.mark.parametrize("offset", [1, 4, 8])
def test_create_in_rejects_a_misaligned_buffer(offset: int) -> None:
    need = _testing.capi_memsize()
    st, out_null, msg = _testing.capi_create_in({}, offset, need + 64)
    assert st == 104 and out_null  # TSR_RT_BUFFER_MISALIGNED, *out = NULL
    assert "aligned to 16 bytes" in msg
    assert _testing.capi_status_string(104) == "buffer misaligned"


def test_create_in_rejects_a_small_buffer_and_takes_an_exact_one() -> None:
    need = _testing.capi_memsize()
    for size in (0, 1, need // 2, need - 1):
        st, out_null, msg = _testing.capi_create_in({}, 0, size)
        assert st == 103 and out_null, (size, st)  # TSR_RT_BUFFER_TOO_SMALL
        assert f"{need} bytes needed" in msg and f"{size} given" in msg
    assert _testing.capi_status_string(103) == "buffer too small"
    for size in (need, need + 1, 2 * need):
        assert _testing.capi_create_in({}, 0, size) == (0, False, "")
        assert _testing.capi_create_in({}, 16, size)[0] == 0  # any 16-aligned address


def test_create_in_validates_before_the_size() -> None:
    """Bad parameters are reported as such whatever the buffer (a bad N must not size one)."""
    for size in (0, 10**6):
        st, out_null, msg = _testing.capi_create_in({"N": 101}, 0, size)
        assert st == 101 and out_null and msg == "N must be <= 100, got 101"
    st, out_null, msg = _testing.capi_create_in({}, 0, 10**6, msg_len=8)
    assert st == 0 and not out_null and msg == ""
    st, out_null, msg = _testing.capi_create_in({"N": 0}, 0, 10**6, msg_len=8)
    assert st == 101 and out_null and msg == "N must "  # truncated to msg_len - 1 characters


def test_a_set_whose_riccati_equation_fails_has_a_size_and_create_refuses_it() -> None:
    """Creation validates once and the sizing pass solves no Riccati equation (the weight
    sizes nothing): a terminal_riccati set without a usable solution (a huge tension torque
    against the paper's R_l) passes tsr_rt_validate and has the size of its twin without the
    terminal weight; tsr_rt_create and tsr_rt_create_in, which solve it, refuse it."""
    paper = tsr_rt.Scenario.paper()
    T = np.array([0.0, 1e9, 0.0])
    st, sigma_eq = _testing.capi_equilibrium(paper.C, paper.alpha, paper.beta, paper.l0, T)
    assert st == 0
    twin = {"J": (np.eye(3) * 1e9).ravel().tolist(), "T": T.tolist(), "sigma_eq": sigma_eq.tolist()}
    fields = {**twin, "terminal_riccati": 1}
    _testing.CApiController(twin)
    assert _testing.capi_validate(fields) == (0, "")
    need = _testing.capi_memsize(fields)
    assert need == _testing.capi_memsize(twin) > 0
    refusal = "tsr_rt::Controller: terminal Riccati equation has no usable solution"
    with pytest.raises(ValueError, match="^invalid parameters: " + refusal):
        _testing.CApiController(fields)
    st, out_null, msg = _testing.capi_create_in(fields, 0, need)
    assert st == 101 and out_null and msg.startswith(refusal)


# --------------------------------------------------------------------------------------
# tsr_rt_equilibrium for a geometry of the caller's own
# --------------------------------------------------------------------------------------
def test_c_equilibrium_random_geometries() -> None:
    """Residual torque BN0 x R(sigma) T ~ 0 on the stable branch, by the smallest rotation from
    the reference, checked with this file's own numpy (tests/rotations.py, tests/tether_reference.py), and equal to the
    Python tsr_rt.equilibrium_from on the same lever arm."""
    from rotations import mrp_dcm, unit
    from tether_reference import lever_arm

    from tsr_rt.equilibria import equilibrium_from

    rng = np.random.default_rng(21)
    for k in range(300):
        C = rng.uniform(-3, 3, 3)
        alpha, beta, l0 = rng.uniform(-np.pi, np.pi), rng.uniform(-np.pi / 2, np.pi / 2), rng.uniform(0.1, 3.0)
        T = rng.uniform(0.5, 300.0) * unit(rng)
        ref = None if k % 3 == 0 else rng.uniform(0, 1) * unit(rng)
        st, sig = _testing.capi_equilibrium(C, alpha, beta, l0, T, ref)
        assert st == 0
        arm = lever_arm(C, alpha, beta, l0)
        R, Rref = mrp_dcm(sig), mrp_dcm(np.zeros(3) if ref is None else ref)
        assert np.linalg.norm(np.cross(arm, R @ T)) <= 1e-10 * np.linalg.norm(arm) * np.linalg.norm(T)
        assert arm @ (R @ T) > 0.0  # stable branch
        assert sig @ sig <= 1.0 + 1e-12
        # smallest rotation from the reference: the angle between R_ref T and BN0
        expect = np.arccos(np.clip((Rref @ T) @ arm / np.linalg.norm(T) / np.linalg.norm(arm), -1, 1))
        got = np.arccos(np.clip((np.trace(R @ Rref.T) - 1.0) / 2.0, -1, 1))
        np.testing.assert_allclose(got, expect, rtol=0, atol=1e-7)
        np.testing.assert_allclose(sig, equilibrium_from(arm, T, reference=ref), rtol=0, atol=1e-14)


def test_c_equilibrium_paper_and_bad_input() -> None:
    s = tsr_rt.Scenario.paper()
    st, sig = _testing.capi_equilibrium(s.C, s.alpha, s.beta, s.l0, s.T)
    assert st == 0
    np.testing.assert_allclose(sig, tsr_rt.equilibrium(s), rtol=0, atol=1e-14)
    np.testing.assert_allclose(sig, [-0.067847, 0.0, 0.219568], rtol=0, atol=1e-6)  # docs/paper.md
    nan = float("nan")
    for args in ((s.C, s.alpha, s.beta, s.l0, np.zeros(3)),          # no tension direction
                 (np.zeros(3), 0.0, 0.0, 0.0, s.T),                  # no lever arm
                 (s.C, nan, s.beta, s.l0, s.T), (s.C, s.alpha, s.beta, float("inf"), s.T),
                 (s.C, s.alpha, s.beta, s.l0, np.array([nan, 1.0, 0.0]))):
        st, sig = _testing.capi_equilibrium(*args)
        assert st == 100 and np.all(np.isnan(sig))  # TSR_RT_INVALID_ARGUMENT, output untouched
    st, sig = _testing.capi_equilibrium(s.C, s.alpha, s.beta, s.l0, s.T, np.array([0.0, nan, 0.0]))
    assert st == 100 and np.all(np.isnan(sig))
