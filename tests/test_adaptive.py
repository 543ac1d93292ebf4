"""Uncertain dynamics, the ``adaptive`` option (issue 14, item 2): the online estimate of J and
C converges to the plant's on a noise-free run, its guards hold through the controller, a reset
restores the nominal values, with ``adaptive = false`` the tuning rows change no bit of the
closed loop, and the study command runs. The estimator's own guards, on
data of the simulator's plant, are in tests/cpp/test_inertia_estimator.cpp."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

import tsr_rt
from tsr_rt import _core, _testing, rotations
from tsr_rt.equilibria import residual_torque
from tsr_rt.geometry import lever_arm
from tsr_rt.studies.compare import standard_initial_conditions

from tiers import tiers


def _plant(s: tsr_rt.Scenario) -> tsr_rt.Scenario:
    """J x 1.3 with products of inertia, C off by (0.15, -0.1, 0.12) m: not the nominal model."""
    J = 1.3 * np.array(s.J)
    J[0, 1] = J[1, 0] = 150.0
    J[0, 2] = J[2, 0] = -90.0
    J[1, 2] = J[2, 1] = 60.0
    return dataclasses.replace(s, J=J, C=np.array(s.C) + [0.15, -0.1, 0.12], sigma_eq=None)


def _adapted(s: tsr_rt.Scenario, duration: float = 30.0, **fields) -> tuple[tsr_rt.Controller, tsr_rt.Scenario]:
    plant = _plant(s)
    ctrl = tsr_rt.Controller(s, adaptive=True, **fields)
    tsr_rt.simulate(ctrl.scenario, duration, *standard_initial_conditions(1)[1], controller=ctrl, plant_scenario=plant)
    return ctrl, plant


def _loops(**controller_fields) -> dict[str, np.ndarray]:
    """Controls (K, 4) of the three paths the option touches, each on a plant that is not the
    controller's model: the C++ batch loop with a measured tension (set_tension every step),
    the per-sample Python loop, and the stagewise QP with a tension profile."""
    ics = standard_initial_conditions(2)
    rec, paper = tsr_rt.Scenario.recommended(), tsr_rt.Scenario.paper()
    out = {}
    r = tsr_rt.simulate(dataclasses.replace(rec, **controller_fields), 30.0, *ics[1],
                        plant_scenario=_plant(rec))
    out["batch_recommended"] = r.u
    r = tsr_rt.simulate(dataclasses.replace(paper, **controller_fields), 20.0, *ics[0],
                        plant_scenario=_plant(paper), on_step=lambda k: None)
    out["per_sample_paper"] = r.u
    prof = [{"type": "step", "start": 8.0, "magnitude": 60.0},
            {"type": "direction", "start": 12.0, "end": 16.0, "direction": [0.1, 1.0, 0.05]}]
    plant = dataclasses.replace(_plant(rec), tension_profile=prof)
    r = tsr_rt.simulate(dataclasses.replace(rec, N=20, qp_path=2, **controller_fields), 20.0, *ics[2],
                        plant_scenario=plant)
    out["stagewise_profile"] = r.u
    return out


def test_adaptive_off_ignores_the_tuning_rows() -> None:
    """With adaptive = false, every adapt_* row moved far from its default leaves the three
    loops' controls the same, bit for bit: the estimator is not on the path at all."""
    base = _loops()
    got = _loops(adapt_window=3, adapt_forgetting=0.5, adapt_residual_std=1e-3, adapt_rate_noise=0.0,
                 adapt_excitation=0.0, adapt_J_range=0.9, adapt_C_range=2.0, adapt_max_step=1.0)
    for name, u in got.items():
        assert np.all(np.isfinite(u)) and np.abs(u).max() > 0.0, name
        assert np.array_equal(u, base[name]), (name, np.abs(u - base[name]).max())


def test_estimate_converges_to_the_plant_noise_free(recommended) -> None:
    """30 s of closed loop on a plant off by 30 % in J (products included) and 0.21 m in C,
    no measurement noise (adapt_rate_noise = 0): the J the model uses is within 0.5 kg m^2 of
    the plant's (0.14 kg m^2 reached, of entries up to 3900) and C within 1 mm (0.27 mm)."""
    ctrl, plant = _adapted(recommended, adapt_rate_noise=0.0)
    dJ = np.abs(ctrl.inertia_estimate - np.array(plant.J)).max()
    dC = np.linalg.norm(ctrl.capture_point_estimate - np.array(plant.C))
    print(f"\nafter 30 s: max |J - J_plant| = {dJ:.3g} kg m^2, |C - C_plant| = {dC:.3g} m, {ctrl.estimator_counts}")
    assert dJ < 0.5 and dC < 1e-3
    assert ctrl.estimator_counts["fallbacks"] == 0
    # The equilibrium moved with the estimate: one of the estimated lever arm, near the plant's.
    arm = lever_arm(ctrl.capture_point_estimate, plant.alpha, plant.beta, plant.l0)
    T = np.array(plant.T)
    assert np.linalg.norm(np.cross(arm, rotations.dcm(ctrl.sigma_eq) @ T)) < 1e-9 * np.linalg.norm(arm) * np.linalg.norm(T)
    assert np.linalg.norm(residual_torque(plant, ctrl.sigma_eq)) < 1e-3 * np.linalg.norm(T)


def test_default_tuning_converges_too(recommended) -> None:
    """The defaults (rate noise 1e-4 rad/s assumed, excitation gate on) on the same noise-free run."""
    ctrl, plant = _adapted(recommended)
    assert np.abs(ctrl.inertia_estimate - np.array(plant.J)).max() < 1.0
    assert np.linalg.norm(ctrl.capture_point_estimate - np.array(plant.C)) < 1e-3


def test_off_reports_the_nominal_values(paper) -> None:
    c = tsr_rt.Controller(paper)
    c.step(np.zeros(3), np.zeros(3))
    assert np.array_equal(c.inertia_estimate, np.array(paper.J))
    assert np.array_equal(c.capture_point_estimate, np.array(paper.C))
    assert c.estimator_counts == {"updates": 0, "not_excited": 0, "rejected": 0, "fallbacks": 0}


def test_reset_restores_the_nominal_values(recommended) -> None:
    ctrl, plant = _adapted(recommended, duration=10.0)
    assert np.abs(ctrl.inertia_estimate - np.array(recommended.J)).max() > 100.0  # it did adapt
    ctrl.reset()
    assert np.array_equal(ctrl.inertia_estimate, np.array(recommended.J))
    assert np.array_equal(ctrl.capture_point_estimate, np.array(recommended.C))
    # sigma_eq is back on the nominal geometry's equilibrium circle, and the controller runs on.
    assert np.linalg.norm(residual_torque(recommended, ctrl.sigma_eq)) < 1e-9
    _, info = ctrl.step(np.array(recommended.equilibrium_mrp()), np.zeros(3))
    assert info.status == 0


def test_set_arm_moves_sigma_eq_by_the_smallest_rotation(paper) -> None:
    """TensionTracker.set_arm: the new sigma_eq is an equilibrium of the new arm, reached from
    the old one by a rotation of the angle between the two arms (the smallest possible)."""
    s = dataclasses.replace(paper, sigma_eq=None)
    tr = tsr_rt.equilibria.tension_tracker(s)
    old_arm, old = np.array(tr.arm), np.array(tr.sigma_eq)
    new_arm = old_arm + np.array([0.2, -0.1, 0.3])
    new = np.array(tr.set_arm(new_arm))
    T = np.array(s.T)
    assert np.linalg.norm(np.cross(new_arm, rotations.dcm(new) @ T)) < 1e-12 * np.linalg.norm(new_arm) * np.linalg.norm(T)
    turn = 4.0 * np.arctan(np.linalg.norm(rotations.relative(new, old)))
    between = np.arccos(np.dot(old_arm, new_arm) / (np.linalg.norm(old_arm) * np.linalg.norm(new_arm)))
    assert turn == pytest.approx(between, abs=1e-12)
    assert np.array_equal(tr.arm, new_arm)
    with pytest.raises(ValueError):
        tr.set_arm(np.array([np.nan, 0.0, 1.0]))


def test_guards_through_the_controller_nan_and_huge_inputs(recommended) -> None:
    """Non-finite measurements (status 4) and a tension of 1e200 N store no non-finite or
    indefinite estimate; the nominal values stand in when a guard fails."""
    plant = _plant(recommended)
    nan3 = np.full(3, np.nan)
    c = tsr_rt.Controller(recommended, adaptive=True, on_invalid="status")
    T = np.array(recommended.T)
    pl = _core.Plant(np.array(plant.J), np.array(plant.C), plant.alpha, plant.beta, plant.l0, T, plant.dT, 20)
    sig, w = np.zeros(3), np.radians([2.0, -1.0, 3.0])
    for k in range(300):
        if k % 50 == 10:
            u, info = c.step(nan3, w, tension=T)
            assert info.status == 4
        else:
            u, info = c.step(sig, w, tension=T * (1e200 if 100 <= k < 150 else 1.0))
        J = c.inertia_estimate
        assert np.all(np.isfinite(J)) and np.all(np.isfinite(c.capture_point_estimate))
        assert np.all(np.linalg.eigvalsh(J) > 0.0)
        assert np.all(np.isfinite(u))
        sig, w = pl.advance(sig, w, u)
    n = c.estimator_counts
    print(f"\n{n}")
    assert n["rejected"] + n["fallbacks"] > 0 and n["updates"] > 0


def test_c_api_takes_the_option() -> None:
    c = _testing.CApiController({"adaptive": 1, "N": 10})
    for _ in range(30):
        u, st = c.step(np.zeros(3), np.array([0.01, 0.02, 0.0]))
        assert st == 0 and np.all(np.isfinite(u))


def test_adaptive_study_command(tmp_path) -> None:
    """`tsr-rt adaptive` on the paper initial condition only: outputs, JSON, figure, exit 0."""
    from tsr_rt.cli import main

    out = tmp_path / "ad"
    rc = main(["adaptive", "--cases", "0", "--duration", "150", "--workers", "1", "--quiet", "--out", str(out)])
    assert rc == 0
    data = json.loads((out / "adaptive.json").read_text())
    from tsr_rt.studies.adaptive import SETS

    assert set(data["summary"]) == set(SETS)
    for which in SETS:
        on, off = data["summary"][which]["on"], data["summary"][which]["off"]
        assert on["runs"] == off["runs"] == 1
        # The model's estimate ends far closer to the plant than the nominal values are.
        assert on["final_J_error_rel_p50"] < 0.01 * off["final_J_error_rel_p50"]
        assert on["final_C_error_m_p50"] < 0.01 * off["final_C_error_m_p50"]
    assert (out / "adaptive_estimation.png").stat().st_size > 10_000
    assert "| plant | adaptive | success |" in (out / "adaptive.md").read_text()
    assert tsr_rt.Scenario.from_toml(out / "scenario.toml") == tsr_rt.Scenario.recommended()


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")  # norms of the 1e300 draws
@pytest.mark.parametrize("quota", tiers(6_000, 30_000))
def test_random_scenarios_and_sequences_with_adaptive_on(quota: int) -> None:
    """The per-step contract of tests/test_properties.py (bounds, TM rate, safe control on
    status 4) with adaptive on and its tuning drawn anywhere in the schema's bounds, on random
    scenarios, measurement sequences of any magnitude and tension streams; the estimate the model
    uses stays finite and positive definite throughout."""
    import test_properties as tp

    rng = np.random.default_rng(14_2 + quota)
    steps = n_scen = 0
    while steps < quota:
        base = tp.random_scenario(rng, n_max=15)
        s = dataclasses.replace(
            base, adaptive=True, adapt_window=int(rng.integers(1, 21)), adapt_forgetting=float(rng.uniform(0.5, 1.0)),
            adapt_residual_std=tp._logu(rng, 1e-3, 10.0),
            adapt_rate_noise=0.0 if rng.random() < 0.3 else tp._logu(rng, 1e-6, 1e-2),
            adapt_excitation=float(rng.uniform(0.0, 50.0)), adapt_J_range=float(rng.uniform(0.05, 1.0)),
            adapt_C_range=tp._logu(rng, 1e-2, 5.0), adapt_max_step=float(rng.uniform(0.01, 1.0)))
        pair = tp.make_pair(s)
        if pair is None:
            continue
        py, _ = pair
        n_scen += 1
        k = tp.Contract(s, "python")
        n = tp._steps_for(s.N)
        steps += n
        S, W = tp.sequence(rng, s, py.sigma_eq, n)
        tensions = tp.tension_stream(rng, s, n)
        for i in range(n):
            if rng.random() < 0.01:
                py.reset(np.zeros(4))
                k.reset(np.zeros(4))
            u, info = py.step(S[i], W[i], tension=tensions[i])
            k.check(S[i], W[i], u, info.status)
            J = py.inertia_estimate
            assert np.all(np.isfinite(J)) and np.all(np.isfinite(py.capture_point_estimate))
            assert np.linalg.eigvalsh(0.5 * (J + J.T))[0] > 0.0, J
            assert np.all(np.isfinite(py.sigma_eq))
    print(f"\nadaptive on: {steps} steps over {n_scen} random scenarios")
