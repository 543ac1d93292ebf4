"""The C++ plant and the batch closed loop against their independent references: the numpy
plant (python/tsr_rt/sim/plant.py) and the closed loop stepped from Python."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from tsr_rt import Controller, Scenario, _core, simulate
from tsr_rt.sim.plant import Plant as NumpyPlant
from tsr_rt.sim.simulate import make_plant
from tsr_rt.tension_profile import TensionProfile
from tsr_rt.studies.montecarlo.draw import Navigation, Perturbations, draw_case

TOL = 1e-10
DURATION = 200.0

# A profile with every kind of segment the plant must follow within the 200 s.
PROFILE = [
    {"type": "ramp", "start": 10.0, "end": 30.0, "magnitude": 60.0},
    {"type": "sinusoid", "start": 40.0, "end": 80.0, "amplitude": 10.0, "period": 7.0},
    {"type": "slack", "start": 90.0, "end": 95.0},
    {"type": "direction", "start": 110.0, "end": 130.0, "direction": [0.1, 0.98, 0.05]},
    {"type": "step", "start": 150.0, "magnitude": 80.0},
]


def _mismatched(paper: Scenario) -> tuple[Scenario, Scenario]:
    """(controller scenario, plant scenario): the plant's inertia (with products), capture
    point and tension differ from the controller's, and its tension follows PROFILE."""
    J = np.array(paper.J, dtype=float) * np.outer([1.1, 0.95, 1.05], [1.1, 0.95, 1.05])
    J[0, 1] = J[1, 0] = 40.0
    J[1, 2] = J[2, 1] = -25.0
    plant = dataclasses.replace(paper, J=J, C=np.array(paper.C) + [0.03, -0.02, 0.01],
                                T=[1.0, 72.0, -2.0], tension_profile=PROFILE)
    return paper, plant


def test_cpp_plant_matches_numpy_plant_over_200_s_with_profile_and_mismatch(paper) -> None:
    ctrl_s, plant_s = _mismatched(paper)
    # The controls and tensions of a real closed loop (numpy plant), replayed open loop on both.
    ref = simulate(ctrl_s, DURATION, omega0=np.radians([2.0, -3.0, 1.5]), plant_scenario=plant_s, plant="numpy")
    assert ref.slack.any() and np.ptp(ref.u[:, 0]) > 0.1  # the run exercises slack and the TM
    n = 20
    prof = TensionProfile.of(plant_s)
    K = ref.t.size
    T_sub = prof.sample((np.arange(K)[:, None] * plant_s.dT + plant_s.dT / n * np.arange(n)).ravel())
    cpp, ref_plant = make_plant(plant_s, n, "cpp"), NumpyPlant(plant_s, n)
    sc, wc = ref.sigma[0].copy(), ref.omega[0].copy()
    sn, wn = sc.copy(), wc.copy()
    worst = 0.0
    for k in range(K):
        sc, wc = cpp.advance(sc, wc, ref.u[k], T_sub[k * n:(k + 1) * n])
        sn, wn = ref_plant.advance(sn, wn, ref.u[k], T_sub[k * n:(k + 1) * n])
        worst = max(worst, float(np.abs(sc - sn).max()), float(np.abs(wc - wn).max()))
    assert worst <= TOL
    assert cpp.switches == ref_plant.switches


def test_batch_closed_loop_matches_python_loop_on_numpy_plant(paper) -> None:
    ctrl_s, plant_s = _mismatched(paper)
    w0 = np.radians([2.0, -3.0, 1.5])
    ref = simulate(ctrl_s, DURATION, omega0=w0, plant_scenario=plant_s, plant="numpy")
    res = simulate(ctrl_s, DURATION, omega0=w0, plant_scenario=plant_s)  # the C++ batch loop
    for f in ("sigma", "omega", "u", "sigma_e", "tension_torque", "sigma_eq_t", "tension"):
        np.testing.assert_allclose(getattr(res, f), getattr(ref, f), rtol=0, atol=TOL, err_msg=f)
    np.testing.assert_array_equal(res.status, ref.status)
    np.testing.assert_array_equal(res.slack, ref.slack)
    assert res.shadow_switches == ref.shadow_switches
    assert res.settling_time() == ref.settling_time()


def test_paper_run_is_the_readme_figures(paper) -> None:
    res = simulate(paper, 200.0)
    s = res.summary()
    assert s["settling_time_s"] == pytest.approx(125.7)
    assert s["final_dl_m"] == pytest.approx(0.3027, abs=5e-5)


def test_navigation_noise_arrays_are_the_hooks_draws(paper) -> None:
    p = Perturbations()
    T = np.tile(np.array(paper.T, dtype=float), (50, 1))
    sn, wn, Tm = Navigation(7, p).noise_arrays(50, T)
    hook = Navigation(7, p)
    s0, w0 = np.array([0.1, -0.2, 0.3]), np.array([0.01, 0.0, -0.02])
    for k in range(50):
        s, w, Tk = hook(k, 0.1 * k, s0, w0, T[k])
        np.testing.assert_allclose(Tk, Tm[k], rtol=0, atol=1e-12)
        np.testing.assert_allclose(w, w0 + wn[k], rtol=0, atol=1e-15)
        np.testing.assert_allclose(s, _compose(sn[k], s0), rtol=0, atol=1e-15)


def _compose(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    from tsr_rt import rotations
    return rotations.shortest(rotations.compose(a, b))


def test_monte_carlo_case_batch_matches_per_sample_hook(paper) -> None:
    p = Perturbations()
    c = draw_case(paper, 0, 3, p)
    kw = dict(plant_scenario=c["plant"])
    res = simulate(paper, 100.0, c["sigma0"], c["omega0"], measurement=Navigation(c["noise_seed"], p), **kw)
    nav = Navigation(c["noise_seed"], p)
    ref = simulate(paper, 100.0, c["sigma0"], c["omega0"], measurement=lambda *a: nav(*a), plant="numpy", **kw)
    for f in ("sigma", "omega", "u", "sigma_eq_t"):
        np.testing.assert_allclose(getattr(res, f), getattr(ref, f), rtol=0, atol=TOL, err_msg=f)


def test_batch_loop_stops_on_a_nonfinite_measurement_as_the_python_path_raises(paper) -> None:
    ctrl = Controller(paper)
    plant = make_plant(paper, 20)
    noise = np.zeros((10, 3))
    noise[4, 1] = np.inf
    with pytest.raises(ValueError, match="sigma_noise must be finite"):
        _core.closed_loop(ctrl._c, plant, 10, np.zeros(3), np.zeros(3), sigma_noise=noise)
    big = Controller(paper)
    r = _core.closed_loop(big._c, make_plant(paper, 20), 5, np.zeros(3), np.array([np.nan, 0, 0]))
    assert r["samples"] == 0


def test_plant_refuses_bad_construction_and_tension_shapes(paper) -> None:
    with pytest.raises(ValueError, match="substeps"):
        make_plant(paper, 0)
    with pytest.raises(ValueError, match="invertible"):
        _core.Plant(np.zeros((3, 3)), np.zeros(3), 0.0, 0.0, 1.0, np.ones(3), 0.1, 5)
    p = make_plant(paper, 4)
    with pytest.raises(ValueError, match="T must have 4 x 3 entries"):
        p.advance(np.zeros(3), np.zeros(3), np.zeros(4), np.zeros((3, 3)))
    # One vector held over the sample is the same as that vector at every substep.
    a = p.advance(np.zeros(3), np.zeros(3), np.zeros(4), [0.0, 70.0, 1.0])
    b = p.advance(np.zeros(3), np.zeros(3), np.zeros(4), np.tile([0.0, 70.0, 1.0], (4, 1)))
    np.testing.assert_array_equal(a[0], b[0])
