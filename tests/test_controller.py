"""Tests of the SQP-RTI controller (tsr_rt.Controller) against a converged IPOPT baseline.

The reference is tsr_rt.baselines.IpoptController: the same OCP (cost, terminal options,
bounds, m RK4 substeps of tsr_rt.baselines.model) solved to full convergence by CasADi + IPOPT. It is
never the C++ code under test. Closed-loop runs use the paper scenario from rest at the
LVLH-aligned attitude (sigma = 0, omega = 0, previous control 0), docs/paper.md's initial state.

Run with ``-s`` to see the measured figures.
"""

from __future__ import annotations

import dataclasses
import subprocess
import sys
import time

import numpy as np
import pytest

from tsr_rt import Controller, Scenario, SimResult, simulate
from tsr_rt.core_params import param_vector
from tsr_rt import _core as core
from tsr_rt.sim.plant import Plant
from tsr_rt.metrics import SETTLE_TOL

ZERO3 = np.zeros(3)
DURATION = 200.0          # s, closed-loop runs
FIRST_CONTROL_TOL = 1e-6  # brief: converged SQP and IPOPT first controls agree to this
# The later moves of the plan can sit on a bound with a zero multiplier (with N = 2 and no
# terminal weight u_1 = u_0 exactly, so u_1 is weakly active whenever u_0 is saturated). An
# interior point stops a distance d off such a bound with 2 R_tau d^2 ~ compl_inf_tol
# (1e-13 in IpoptController): d ~ sqrt(1e-13 / 2e-3) = 7e-6. Measured 5.7e-6 (t = 3 s).
PLAN_TOL = 1e-5


@pytest.fixture(scope="module")
def baselines():
    """tsr_rt.baselines (needs casadi, the 'test' extra); the IPOPT tests skip without it."""
    return pytest.importorskip("tsr_rt.baselines")


def _variants() -> dict[str, Scenario]:
    s = Scenario.paper()
    return {
        "paper": s,
        "terminal_weight": dataclasses.replace(s, terminal_weight=10.0),
        "N5": dataclasses.replace(s, N=5),
        "N5_terminal": dataclasses.replace(s, N=5, terminal_weight=10.0, terminal_soft=1e3),
        # Every other OCP option the baseline implements (terminal_riccati it refuses):
        "S": dataclasses.replace(s, N=5, S_l=1000.0, S_tau=0.1 * np.eye(3)),
        "stage_from_one": dataclasses.replace(s, N=5, stage_from_one=True, terminal_weight=2.0),
        "dl_rate": dataclasses.replace(s, N=5, dl_rate_max=0.05),  # active: dl(0) = 0.005 m
        "recommended_no_riccati": dataclasses.replace(Scenario.recommended(), terminal_riccati=False),
    }


def test_ipopt_refuses_terminal_riccati(baselines):
    with pytest.raises(ValueError, match="does not implement terminal_riccati"):
        baselines.IpoptController(Scenario.recommended())


VARIANTS = _variants()


def test_baseline_runs_without_the_source_tree(paper, tmp_path):
    """The installed package carries the CasADi model: the baseline imports and steps from a
    directory outside the repository with nothing added to sys.path, and never imports the
    repository's ``codegen``."""
    pytest.importorskip("casadi")
    code = ("import sys, numpy as np, tsr_rt, tsr_rt.baselines as b\n"
            "assert 'codegen' not in sys.modules and not any('codegen' in k for k in sys.modules)\n"
            "u, info = b.IpoptController(tsr_rt.Scenario.paper()).step(np.zeros(3), np.zeros(3))\n"
            "print(info.status, *u)\n")
    res = subprocess.run([sys.executable, "-I", "-c", code], cwd=tmp_path, capture_output=True, text=True,
                         timeout=300)
    assert res.returncode == 0, res.stderr
    status, *u = res.stdout.split()
    assert status == "0"
    ref, _ = Controller(paper, max_sqp_iter=50).step(ZERO3, ZERO3)
    np.testing.assert_allclose(np.array(u, dtype=float), ref, rtol=0, atol=FIRST_CONTROL_TOL)


def test_baseline_model_is_the_exported_one(baselines):
    """codegen's model (codegen/layout.py) and the baseline's (the compiled core's layout) are
    one definition on one layout: the same sizes and the same discrete step."""
    from codegen import model as cgm

    M = baselines.MODEL
    assert (M.NX, M.NU, M.NP, M.offsets) == (cgm.MODEL.NX, cgm.MODEL.NU, cgm.MODEL.NP, cgm.MODEL.offsets)
    s = VARIANTS["N5_terminal"]
    p = param_vector(s)
    x, u = np.array([0.1, -0.2, 0.05, 0.01, 0.0, -0.02]), np.array([0.3, 1.0, -2.0, 0.5])
    a = np.asarray(M.discrete_step(s.m)(x, u, p)[0]).ravel()
    b = np.asarray(cgm.discrete_step(s.m)(x, u, p)[0]).ravel()
    np.testing.assert_array_equal(a, b)
    np.testing.assert_allclose(a, core.step(x, u, p), rtol=0, atol=1e-12)


@pytest.fixture(scope="module")
def rti_run(paper) -> SimResult:
    return simulate(paper, DURATION)


@pytest.fixture(scope="module")
def ipopt_run(paper, baselines) -> tuple[SimResult, float]:
    """IPOPT closed loop over the same run; also the wall time per step of the whole loop."""
    ctrl = baselines.IpoptController(paper)
    t0 = time.perf_counter()
    r = simulate(paper, DURATION, controller=ctrl)
    return r, (time.perf_counter() - t0) / r.t.size


def _state_distance(a: SimResult, b: SimResult) -> np.ndarray:
    """Per-sample max |difference| of the error state [sigma_e, omega]."""
    return np.abs(np.hstack([a.sigma_e - b.sigma_e, a.omega - b.omega])).max(axis=1)


def _report(name: str, r: SimResult) -> None:
    sm = r.summary()
    print(f"\n[{name}] settling {sm['settling_time_s']:.1f} s, final dl {sm['final_dl_m']:.4f} m, "
          f"final thrust (max |tau_F|) {sm['final_thrust_Nm']:.3f} N m, tau_F final "
          f"{np.array2string(r.u[-1, 1:], precision=3)}, tension torque {sm['final_tension_torque_Nm']:.3f} "
          f"N m, final |x| {sm['final_x_norm']:.2e}, median step {sm['median_step_time_us']:.1f} us")


# --------------------------------------------------------------------------------------
# Agreement of the converged SQP with IPOPT on single OCPs
# --------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", list(VARIANTS))
def test_first_control_matches_ipopt(name, baselines):
    """From rest at the LVLH attitude, u_prev = 0: converged SQP == IPOPT (first move and plan)."""
    s = VARIANTS[name]
    c = Controller(s, max_sqp_iter=50)
    b = baselines.IpoptController(s)
    u, info = c.step(ZERO3, ZERO3)
    ub, ib = b.step(ZERO3, ZERO3)
    assert info.status == 0, info.status_text
    assert ib.status == 0, ib.status_text
    d = np.abs(u - ub).max()
    dplan = np.abs(c.plan() - b.plan()).max()
    print(f"\n[{name}] first control SQP {u}, |SQP - IPOPT| = {d:.2e} (plan {dplan:.2e}), "
          f"SQP iterations {info.sqp_iterations}, IPOPT iterations {ib.qp_iterations}")
    assert d <= FIRST_CONTROL_TOL
    assert dplan <= PLAN_TOL
    np.testing.assert_allclose(info.x, ib.x, rtol=0, atol=1e-14)
    assert info.cost == pytest.approx(ib.cost, rel=1e-9)
    assert np.all(u >= s.u_min) and np.all(u <= s.u_max)


@pytest.mark.parametrize("name", ["paper", "N5_terminal"])
def test_later_states_match_ipopt(name, rti_run, baselines):
    """States along the RTI closed loop (saturated start, swings, settled), with the control
    applied just before as u_prev: converged SQP == IPOPT. One instance each, reset between."""
    s = VARIANTS[name]
    r = rti_run
    c = Controller(s, max_sqp_iter=50)
    b = baselines.IpoptController(s)
    worst, worst_plan = 0.0, 0.0
    for t in (0.5, 3.0, 12.0, 40.0, 90.0, 160.0):
        k = int(round(t / s.dT))
        c.reset(r.u[k - 1])
        b.reset(r.u[k - 1])
        u, info = c.step(r.sigma[k], r.omega[k])
        ub, ib = b.step(r.sigma[k], r.omega[k])
        assert info.status == 0 and ib.status == 0, (t, info.status_text, ib.status_text)
        d, dplan = np.abs(u - ub).max(), np.abs(c.plan() - b.plan()).max()
        worst, worst_plan = max(worst, d), max(worst_plan, dplan)
        assert d <= FIRST_CONTROL_TOL, (t, u, ub)
        assert dplan <= PLAN_TOL, (t, c.plan(), b.plan())
    print(f"\n[{name}] later states: max |SQP - IPOPT| first control {worst:.2e}, "
          f"rest of the plan {worst_plan:.2e}")


def test_tension_argument_matches_ipopt(paper, baselines):
    """A tension other than the scenario's, passed to step(), reaches the model of both."""
    T2 = np.array([5.0, 60.0, -8.0])
    sigma, omega = np.array([0.05, -0.1, 0.2]), np.array([0.01, -0.02, 0.005])
    c = Controller(paper, max_sqp_iter=50)
    b = baselines.IpoptController(paper)
    u_nom, _ = Controller(paper, max_sqp_iter=50).step(sigma, omega)
    u, info = c.step(sigma, omega, tension=T2)
    ub, ib = b.step(sigma, omega, tension=T2)
    assert info.status == 0 and ib.status == 0
    assert np.abs(u - u_nom).max() > 1e-3  # the tension matters
    assert np.abs(u - ub).max() <= FIRST_CONTROL_TOL


# --------------------------------------------------------------------------------------
# Closed loop
# --------------------------------------------------------------------------------------
def test_rti_closed_loop(paper, rti_run):
    """Plain RTI, 200 s: in bounds everywhere, all statuses 0, settles and stays settled."""
    r = rti_run
    s = paper
    _report("RTI", r)
    assert r.u.shape == (int(round(DURATION / s.dT)), 4)
    assert np.all(np.isfinite(r.u))
    assert np.all(r.u >= s.u_min), r.u.min(axis=0)
    assert np.all(r.u <= s.u_max), r.u.max(axis=0)
    assert np.all(r.status == 0), np.unique(r.status)
    ts = r.settling_time()
    assert np.isfinite(ts)
    k = int(round(ts / s.dT))
    assert np.all(r.x_norm[k:] < SETTLE_TOL)
    assert r.x_norm[-1] < SETTLE_TOL
    # docs/paper.md (fully converged NMPC, paper-exact cost): ~126 s, dl ~0.30 m, ~12 N m on z.
    assert 115.0 <= ts <= 135.0
    assert r.u[-1, 0] == pytest.approx(0.30, abs=0.02)
    assert np.abs(r.u[-1, 1:]).max() == pytest.approx(12.0, abs=0.5)
    assert np.argmax(np.abs(r.u[-1, 1:])) == 2  # the standing thrust is about z
    assert np.abs(r.u[:, 1:]).max() == pytest.approx(15.0)  # thrusters saturate early


@pytest.mark.campaign  # the IPOPT closed loop takes half a minute; the first controls match it above
def test_ipopt_closed_loop_close_to_rti(paper, rti_run, ipopt_run):
    """The converged NMPC closed loop and the RTI one stay close over the whole 200 s.

    Measured (this machine): max |state difference| 8.1e-8, max |u difference| 9.4e-5 N m
    (thrust; 4.5e-6 m on dl), at the swings around t = 18 s and again ~6e-5 N m at the end.
    That gap is the RTI's (one Gauss-Newton QP per sample): the converged SQP closed loop
    agrees with IPOPT to 4.5e-9 in u and 2e-12 in the state (test below). The bounds assert
    about ten times what was measured: 1e-6 on the state (still ~1e-5 of its initial size
    0.23) and 1e-3 on u (7e-5 of the 15 N m thrust range), so a model, cost or shift
    mistake, which moves the controls by far more, cannot pass.
    """
    r, ri = rti_run, ipopt_run[0]
    per_step = ipopt_run[1]
    s = paper
    _report("IPOPT", ri)
    assert np.all(ri.status == 0), np.unique(ri.status)
    assert np.all(ri.u >= s.u_min) and np.all(ri.u <= s.u_max)
    dx = _state_distance(r, ri)
    du = np.abs(r.u - ri.u).max(axis=0)
    k = int(np.argmax(np.abs(r.u - ri.u).max(axis=1)))
    print(f"[IPOPT] solve time per step: median {np.median(ri.feedback_time) * 1e3:.2f} ms, mean "
          f"{ri.feedback_time.mean() * 1e3:.2f} ms, max {ri.feedback_time.max() * 1e3:.1f} ms; "
          f"closed loop {per_step * 1e3:.2f} ms/step")
    print(f"[RTI vs IPOPT] max |state diff| {dx.max():.2e} (at t = {r.t[np.argmax(dx)]:.1f} s), "
          f"max |u diff| per component {np.array2string(du, precision=2)} (worst at t = {r.t[k]:.1f} s)")
    assert dx.max() <= 1e-6
    assert du.max() <= 1e-3
    assert abs(r.settling_time() - ri.settling_time()) <= s.dT + 1e-12
    assert ri.u[-1, 0] == pytest.approx(r.u[-1, 0], abs=1e-4)


@pytest.mark.campaign
def test_converged_sqp_closed_loop_equals_ipopt(paper, ipopt_run):
    """With max_sqp_iter = 50 the C++ controller is a converged NMPC: same closed loop as IPOPT
    (measured: 4.5e-9 in u, 2e-12 in the state)."""
    r = simulate(paper, DURATION, controller=Controller(paper, max_sqp_iter=50))
    ri = ipopt_run[0]
    assert np.all(r.status == 0)
    dx, du = _state_distance(r, ri).max(), np.abs(r.u - ri.u).max()
    print(f"\n[converged SQP vs IPOPT] max |state diff| {dx:.2e}, max |u diff| {du:.2e}")
    assert dx <= 1e-9
    assert du <= 1e-7


# --------------------------------------------------------------------------------------
# Input validation
# --------------------------------------------------------------------------------------
BAD_VECTORS = [
    np.zeros(2), np.zeros(4), np.zeros((3, 1)), np.zeros((1, 3)), np.float64(0.0), [],
    np.array([0.0, np.nan, 0.0]), np.array([np.inf, 0.0, 0.0]), np.array([0.0, 0.0, -np.inf]),
    np.array(["a", "b", "c"]), np.array([1j, 0, 0]), None,
]


@pytest.mark.parametrize("bad", BAD_VECTORS, ids=repr)
def test_step_rejects_bad_measurement(paper, bad):
    c = Controller(paper)
    fresh_u, _ = Controller(paper).step(ZERO3, ZERO3)
    for call in (c.step, c.feedback):
        with pytest.raises(ValueError):
            call(bad, ZERO3)
        with pytest.raises(ValueError):
            call(ZERO3, bad)
        if bad is not None:  # None means "keep the tension"
            with pytest.raises(ValueError):
                call(ZERO3, ZERO3, tension=bad)
    with pytest.raises(ValueError):
        c.error_state(bad, ZERO3)
    # A rejected call leaves the controller untouched.
    u, _ = c.step(ZERO3, ZERO3)
    assert np.array_equal(u, fresh_u)


@pytest.mark.parametrize("bad", [np.zeros(3), np.zeros(5), np.array([0.0, np.nan, 0.0, 0.0]), "x"],
                         ids=repr)
def test_reset_rejects_bad_u_prev(paper, bad):
    with pytest.raises(ValueError):
        Controller(paper).reset(bad)


def test_ipopt_rejects_bad_measurement(paper, baselines):
    b = baselines.IpoptController(paper)
    for bad in (np.zeros(2), np.array([0.0, np.nan, 0.0]), np.array([np.inf, 0, 0])):
        with pytest.raises(ValueError):
            b.step(bad, ZERO3)
        with pytest.raises(ValueError):
            b.step(ZERO3, bad)
        with pytest.raises(ValueError):
            b.step(ZERO3, ZERO3, tension=bad)


BAD_FIELDS = [
    {"N": 0}, {"N": 101}, {"N": 2.5}, {"m": 0}, {"dT": 0.0}, {"dT": np.nan}, {"dT": -0.1},
    {"R_l": 0.0}, {"R_tau": np.diag([1e-3, 0.0, 1e-3])}, {"R_tau": np.ones((3, 3))},
    {"Q": -np.eye(6)}, {"Q": np.eye(5)}, {"J": np.array([[1.0, 2.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])},
    {"J": np.diag([1.0, -1.0, 1.0])}, {"J": np.diag([1.0, np.inf, 1.0])},
    {"tau_min": np.full(3, 16.0)}, {"tau_max": np.array([15.0, -20.0, 15.0])}, {"dl_max": -0.1},
    {"l0": 0.0}, {"T": np.zeros(3)}, {"C": np.zeros(2)}, {"terminal_weight": -1.0},
    {"terminal_soft": -1.0}, {"alpha": np.nan}, {"sigma_eq": np.array([0.0, np.nan, 0.0])},
    {"sigma_eq": np.zeros(4)},
]


@pytest.mark.parametrize("fields", BAD_FIELDS, ids=lambda f: ",".join(f))
def test_bad_scenario_rejected(fields):
    with pytest.raises(ValueError):
        Controller(dataclasses.replace(Scenario.paper(), **fields))


@pytest.mark.parametrize("field,value", [
    ("N", 0), ("N", 101), ("m", 0), ("dT", 0.0), ("J", np.diag([1.0, -1.0, 1.0])),
    ("R_l", 0.0), ("terminal_weight", -1.0), ("l0", -1.0),
])
def test_controller_validates_behind_scenario(field, value):
    """The C++ constructor checks again: a Scenario altered past its own validation is refused
    with ValueError too (not a crash or a RuntimeError)."""
    s = Scenario.paper()
    object.__setattr__(s, field, value)
    with pytest.raises(ValueError):
        Controller(s)


@pytest.mark.parametrize("kw", [{"max_sqp_iter": 0}, {"qp_max_iter": 0}])
def test_bad_controller_options_rejected(paper, kw):
    with pytest.raises(ValueError):
        Controller(paper, **kw)


# --------------------------------------------------------------------------------------
# Determinism, reset, feedback/prepare
# --------------------------------------------------------------------------------------
def _closed_loop(scenario: Scenario, ctrl, steps: int, split: bool = False):
    """Controls and infos over ``steps`` samples on the plant; ``split`` uses feedback+prepare."""
    plant = Plant(scenario)
    sig, w = np.zeros(3), np.zeros(3)
    us, infos = [], []
    for _ in range(steps):
        if split:
            u, info = ctrl.feedback(sig, w)
            ctrl.prepare()
        else:
            u, info = ctrl.step(sig, w)
        us.append(u)
        infos.append(info)
        sig, w = plant.advance(sig, w, u)
    return np.array(us), infos


def test_reset_restores_initial_behaviour(paper):
    fresh_u, _ = _closed_loop(paper, Controller(paper), 40)
    c = Controller(paper)
    _closed_loop(paper, c, 250)  # through the saturated phase
    c.reset()
    u, _ = _closed_loop(paper, c, 40)
    assert np.array_equal(u, fresh_u)
    # reset(u_prev) == a fresh controller reset to the same u_prev (out-of-bounds is clipped).
    v = np.array([0.4, 20.0, -3.0, 1.0])
    a, b = Controller(paper), Controller(paper)
    _closed_loop(paper, a, 30)
    a.reset(v)
    b.reset(v)
    ua, _ = a.step(np.array([0.1, 0.0, -0.2]), np.array([0.01, 0.0, 0.0]))
    ub, _ = b.step(np.array([0.1, 0.0, -0.2]), np.array([0.01, 0.0, 0.0]))
    assert np.array_equal(ua, ub)
    b.reset(np.clip(v, paper.u_min, paper.u_max))
    uc, _ = b.step(np.array([0.1, 0.0, -0.2]), np.array([0.01, 0.0, 0.0]))
    assert np.array_equal(ua, uc)


def test_two_instances_bit_identical(paper):
    a, b = Controller(paper), Controller(paper)
    plant = Plant(paper)
    sig, w = np.zeros(3), np.zeros(3)
    for _ in range(300):  # interleaved: no shared state between instances
        ua, ia = a.step(sig, w)
        ub, ib = b.step(sig, w)
        assert np.array_equal(ua, ub)
        assert ia.cost == ib.cost and ia.qp_iterations == ib.qp_iterations
        assert np.array_equal(ia.x, ib.x)
        sig, w = plant.advance(sig, w, ua)
    r1 = simulate(paper, 5.0)
    r2 = simulate(paper, 5.0)
    assert np.array_equal(r1.u, r2.u) and np.array_equal(r1.sigma, r2.sigma)


def test_feedback_prepare_equals_step(paper):
    for s in (paper, VARIANTS["N5_terminal"]):
        u1, i1 = _closed_loop(s, Controller(s), 300)
        u2, i2 = _closed_loop(s, Controller(s), 300, split=True)
        assert np.array_equal(u1, u2)
        for a, b in zip(i1, i2):
            assert (a.status, a.qp_iterations, a.sqp_iterations, a.relinearized, a.clipped) == \
                   (b.status, b.qp_iterations, b.sqp_iterations, b.relinearized, b.clipped)
            assert a.cost == b.cost
            assert np.array_equal(a.x, b.x)
        # Only the first step has no prediction to use.
        assert i1[0].relinearized and not any(i.relinearized for i in i1[1:])


def test_cold_qp_gives_the_warm_controls_with_more_iterations(paper) -> None:
    """qp_warm_start = false solves every QP from an empty active set: the controls are those
    of the warm-started solver (same optimum), and the warm start saves active-set changes.
    The dense path's option (the stagewise interior point has no active set to carry over)."""
    s = dataclasses.replace(Scenario.recommended(), N=10, qp_path=1)
    warm, cold = Controller(s), Controller(s, qp_warm_start=False)
    plant = Plant(s)
    sig, w = np.array([0.2, -0.1, 0.15]), np.array([0.05, -0.04, 0.03])
    it_warm = it_cold = 0
    for _ in range(150):
        u, info = warm.step(sig, w)
        u_cold, info_cold = cold.step(sig, w)
        assert info.status == info_cold.status == 0
        np.testing.assert_allclose(u_cold, u, rtol=0, atol=1e-9)
        it_warm, it_cold = it_warm + info.qp_iterations, it_cold + info_cold.qp_iterations
        sig, w = plant.advance(sig, w, u)
    print(f"QP active-set changes over 150 steps: warm {it_warm}, cold {it_cold}")
    assert it_cold > it_warm
