"""The float32 controller (TSR_RT_REAL=float, tsr_rt._core_f32) against the float64 plant.

The reference is the float64 controller on the same run: float must keep its guarantees
(status 0 on every step, the same settling and the same final dl within float's rounding), and
it must really be float (its controls differ from double's by rounding, not by nothing)."""

from __future__ import annotations

import numpy as np
import pytest

from tsr_rt import Controller, Scenario, _core
from tsr_rt.core_params import core
from tsr_rt.sim.simulate import simulate


def test_the_float_module_computes_in_four_bytes() -> None:
    assert _core.REAL_BYTES == 8
    assert core("float32").REAL_BYTES == 4


@pytest.mark.parametrize("name", ["paper", "recommended"])
def test_float32_keeps_the_double_controllers_run(name: str) -> None:
    sc = getattr(Scenario, name)()
    d = simulate(sc, 200.0, precision="float64")
    f = simulate(sc, 200.0, precision="float32")
    assert np.all(f.status == 0), np.unique(f.status, return_counts=True)
    ts_d, ts_f = d.settling_time(), f.settling_time()
    assert np.isfinite(ts_d)
    assert abs(ts_f - ts_d) <= 0.01 * ts_d, (ts_f, ts_d)
    assert abs(f.u[-1, 0] - d.u[-1, 0]) <= 1e-4
    du = np.abs(f.u - d.u).max()
    # Float's rounding, not another controller: the thrust bound is 15 N m, float's unit
    # roundoff 6e-8, and the closed loop carries the differences for 2000 steps.
    assert 0 < du < 1e-2, du


def test_precision_is_checked_by_name() -> None:
    with pytest.raises(ValueError, match="precision must be one of"):
        Controller(Scenario.paper(), precision="float16")
    c = Controller(Scenario.paper(), precision="float32")
    assert c.precision == "float32"
    with pytest.raises(ValueError, match="computes in float32"):
        simulate(Scenario.paper(), 1.0, controller=c, precision="float64")


def test_float32_refuses_a_value_float_cannot_carry() -> None:
    # 1e39 is a finite double beyond float's range (3.4e38): the float build reads it as inf
    # and the field's rule refuses it, saying why, where the double build takes it. (A field
    # where +inf means "off", tension_timeout, takes it as off: the same meaning.)
    sc = Scenario.paper()
    Controller(sc, slack_tension=1e39)
    with pytest.raises(ValueError, match=r"slack_tension must be finite.*beyond float's range"):
        Controller(sc, slack_tension=1e39, precision="float32")


def test_cli_simulate_runs_the_float32_controller(tmp_path) -> None:
    import json

    from tsr_rt.cli import main

    assert main(["simulate", "--precision", "float32", "--quiet", "--duration", "20", "--out", str(tmp_path)]) == 0
    manifest = json.loads((tmp_path / "manifest.json").read_text())
    assert manifest["precision"] == "float32"
    r = np.load(tmp_path / "result.npz")
    ref = simulate(Scenario.paper(), 20.0, precision="float32")
    np.testing.assert_array_equal(r["u"], ref.u)


def test_a_snapshot_does_not_cross_precisions() -> None:
    # The snapshot is the instance's bytes: a float one restored into a double instance (or
    # the reverse) is refused, and the same precision takes it.
    sc = Scenario.paper()
    f, d = Controller(sc, precision="float32"), Controller(sc)
    f.step(np.array([0.1, 0.0, 0.0]), np.zeros(3))
    d.step(np.array([0.1, 0.0, 0.0]), np.zeros(3))
    with pytest.raises(ValueError, match="restore"):
        d.restore(f.snapshot())
    with pytest.raises(ValueError, match="restore"):
        f.restore(d.snapshot())
    g = Controller(sc, precision="float32")
    g.restore(f.snapshot())
    np.testing.assert_array_equal(g.step(np.array([0.05, 0.0, 0.0]), np.zeros(3))[0],
                                  f.step(np.array([0.05, 0.0, 0.0]), np.zeros(3))[0])


# Envelope set #17 of seed 96 (tests/test_envelope.py's draw): state weights over 15 decades and
# a terminal Riccati weight whose eigenvalues span 1.7e9 to 1.5e16.
_WIDE_RICCATI = {
    "J": [64858262.09270272, 1816128.352264312, -12455276.128084665, 1816128.352264312, 73712644.27789284,
          4476293.8123943405, -12455276.128084665, 4476293.8123943405, 59264664.15985351],
    "T": [-5140170.444370755, 10366584.97340201, 1863002.8704498804], "dT": 0.0016509184528241008, "m": 918,
    "N": 3, "Q": np.diag([6.2040661865518e-07, 114113.38687567506, 2.367851609230003e-08, 4595186.165608685,
                          2535965.7568397853, 62651199.129074015]).ravel().tolist(),
    "R_l": 2420.05293173967, "R_tau": np.diag([0.8228595267814931, 4.92405018134992e-11, 0.0003687772317368486]).ravel().tolist(),
    "dl_max": 103.16252000752542, "tau_max": [0.34481043406281525, 2904.5375797254064, 0.08361465460829336],
    "tau_min": [-0.35563900402785054, -1450.3641470606071, -0.0929798515357405], "S_l": 5.08172334693766,
    "S_tau": (6.496179047690331 * np.eye(3)).ravel().tolist(), "terminal_riccati": 1,
}


def test_float32_refuses_a_terminal_riccati_weight_it_cannot_hold() -> None:
    """Double solves this set's terminal Riccati equation (its weight positive definite, by
    numpy's eigenvalues). Float's solution passed the equation's residual test, relative to
    the largest entry, with an eigenvalue of -4.2e14, and every fast measurement then failed
    the stagewise factorisation (status 3). Float now refuses the set at create, with a message."""
    from test_envelope import _in, _with_equilibrium  # tests/ is on the path

    p = _with_equilibrium(_WIDE_RICCATI)
    P = np.asarray(_core.Controller(p).riccati_weight)
    eig = np.linalg.eigvalsh(0.5 * (P + P.T))
    assert eig[0] > 0 and eig[-1] / eig[0] > 1e6, eig
    f32 = core("float32")
    with pytest.raises(ValueError, match="no usable solution in float"):
        f32.Controller(_in(f32, p))


def test_float32_dense_qp_finds_the_rate_limited_step_in_a_wide_box() -> None:
    """Envelope set #3025 of seed 10016 (tests/test_envelope.py's 1e4-set draw): dl may move
    1.45e-4 m a sample inside a box of 0 to 641.9 m, and the unconstrained QP step lies 4.7e4
    away. The dense QP's steps there are of 1e5, and float's sum of them left z 6e-4 off its
    active rate rows; the box's lower side then looked violated, dependent on those rows, and
    the QP returned status 2 (infeasible) on a fast probe, where double solves it. z is now
    recomputed from the active set before a dependent violation counts as infeasibility."""
    import test_envelope  # tests/ is on the path

    outcome, payload = test_envelope._one_set(10016, 3025, precision="float32")
    assert outcome == "ok", (outcome, payload)
