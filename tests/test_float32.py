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
