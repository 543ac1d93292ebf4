"""Issue 7's requirements on the recommended preset, and the comparison tool (tsr_rt.studies.compare).

The requirement tests run the recommended preset and the paper-exact preset (Scenario.paper())
in closed loop for 300 s from the same 21 initial conditions: the paper's (at rest, aligned
with LVLH) and 20 random ones (tsr_rt.studies.compare.random_initial_conditions with its default seed:
uniform random attitudes, rates of random direction and magnitude up to 5 deg/s). A run not
settled at the end counts as settling time = 300 s. These are the initial conditions, the
duration and the metrics of ``tsr-rt compare`` and of bench/tune_recommended.py.

Slow: 42 closed-loop runs of 300 s, in 2 worker processes; about 1.5-2 minutes (the Python
plant dominates). Run with ``-s`` to see the medians.
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from tsr_rt import Scenario, SimResult, simulate
from tsr_rt.studies import compare as C

DURATION = 300.0
CASES = 20
PROCESSES = 2
FINAL_DL_TOL = 0.01      # m, issue 7
STANDING_TOL = 0.1       # N m, issue 7: max |tau_F| over the last 5 s
IMPULSE_CUT = 0.30       # issue 7: median impulse at least 30% below the paper-exact one
RATE_SLACK = 1e-9        # m, on |dl(n) - dl(n-1)| <= dl_rate_max dT
PLANT_FIELDS = ("J", "C", "alpha", "beta", "l0", "T", "dl_max", "tau_min", "tau_max", "dT", "m", "Q",
                "R_l", "R_tau")


@pytest.fixture(scope="module")
def rec(recommended: Scenario) -> Scenario:
    return recommended


@pytest.fixture(scope="module")
def runs(paper: Scenario, rec: Scenario) -> C.CompareRun:
    ics = C.standard_initial_conditions(CASES)
    cr = C.run({"paper": paper, "recommended": rec}, ics, DURATION, processes=PROCESSES,
               keep_case=None)
    print()
    print(C.format_table(cr.rows, "plain", "median"))
    print(f"({len(ics)} initial conditions, {DURATION:g} s, wall {cr.wall_s:.0f} s)")
    return cr


# --- the preset ---------------------------------------------------------------------------
def test_recommended_is_a_point_of_the_tuning_search():
    """Scenario.recommended() (the schema's column) is a scenario the tuning search can reach:
    its fixed TM speed and computed equilibrium, and a value of each searched coordinate."""
    from bench import tune_recommended as T

    rec = Scenario.recommended()
    point = {"S_tau": rec.S_tau[0, 0], "S_l": rec.S_l, "N": rec.N, "stage_from_one": rec.stage_from_one,
             "terminal": "riccati" if rec.terminal_riccati else "none"}
    for k, v in point.items():
        assert v in T.GRID[k], (k, v)
    assert T.scenario_of(point) == rec


def test_recommended_keeps_the_paper_plant(rec):
    p = Scenario.paper()
    for name in PLANT_FIELDS:
        assert np.array_equal(getattr(rec, name), getattr(p, name)), name
    assert np.isfinite(rec.dl_rate_max), "the recommended preset limits the TM speed"


# --- issue 7 requirements -----------------------------------------------------------------
def test_final_dl_returns_to_zero(runs):
    bad = [(i, m["final_dl_m"]) for i, m in enumerate(runs.metrics["recommended"])
           if abs(m["final_dl_m"]) > FINAL_DL_TOL]
    assert not bad, f"final dl beyond {FINAL_DL_TOL} m: {bad}"


def test_no_standing_thrust(runs):
    bad = [(i, m["standing_thrust_Nm"]) for i, m in enumerate(runs.metrics["recommended"])
           if not m["standing_thrust_Nm"] < STANDING_TOL]
    assert not bad, f"standing thrust >= {STANDING_TOL} N m over the last 5 s: {bad}"


def test_median_impulse_30_percent_below_paper(runs):
    med = {n: C.aggregate(runs.metrics[n])["median"]["impulse_Nms"] for n in ("paper", "recommended")}
    print(f"median impulse: paper {med['paper']:.0f}, recommended {med['recommended']:.0f} N m s "
          f"({100 * (1 - med['recommended'] / med['paper']):.1f}% less)")
    assert med["recommended"] <= (1.0 - IMPULSE_CUT) * med["paper"]


def test_median_settling_not_slower_than_paper(runs):
    med = {n: C.aggregate(runs.metrics[n])["median"]["settling_time_s"] for n in ("paper", "recommended")}
    print(f"median settling: paper {med['paper']:.1f} s, recommended {med['recommended']:.1f} s")
    assert med["recommended"] <= med["paper"]


def test_recommended_settles_everywhere(runs):
    m = runs.metrics["recommended"]
    assert all(x["settled"] for x in m), [i for i, x in enumerate(m) if not x["settled"]]


def test_tm_speed_limit_never_exceeded(runs, rec):
    lim = rec.dl_rate_max * rec.dT + RATE_SLACK
    bad = [(i, m["max_dl_step_m"]) for i, m in enumerate(runs.metrics["recommended"]) if m["max_dl_step_m"] > lim]
    assert not bad, f"|dl(n) - dl(n-1)| above {lim} m: {bad}"


def test_status_always_ok(runs):
    for name in ("paper", "recommended"):
        bad = [i for i, m in enumerate(runs.metrics[name]) if m["nonzero_status_steps"]]
        assert not bad, f"{name}: nonzero controller status in runs {bad}"


@pytest.mark.parametrize("v_max", [0.02, 0.1])
def test_tm_speed_limit_every_step(v_max):
    """Directly on the applied controls of a run: the limit binds (the paper's formulation asks
    for more than 0.5 m/s from this state) and |dl(n) - dl(n-1)| <= v_max dT at every step,
    from dl(-1) = 0."""
    s = dataclasses.replace(Scenario.paper(), dl_rate_max=v_max)
    sigma0, omega0 = C.random_initial_conditions(1, seed=7)[0]
    res = simulate(s, 60.0, sigma0, omega0)
    step = np.abs(np.diff(np.concatenate([[0.0], res.u[:, 0]])))
    assert step.max() <= v_max * s.dT + RATE_SLACK
    assert step.max() >= 0.99 * v_max * s.dT  # the limit is active
    assert not np.any(res.status)


# --- the comparison tool ------------------------------------------------------------------
def _fake_result(K: int = 200, dT: float = 0.1) -> SimResult:
    t = np.arange(K) * dT
    k = np.arange(K)
    x = np.exp(-t / 2.0)
    u = np.zeros((K, 4))
    u[:, 0] = np.minimum(0.05 * k, 0.3) * (k < 100)  # ramps at 0.5 m/s, holds 0.3, drops to 0
    u[:, 1] = 2.0 * (k < 50)
    u[:, 3] = -1.0 * (k >= K - 30)  # standing thrust in the last 3 s
    st = np.zeros(K)
    st[5] = 2e-3
    # A real result for every field, then the arrays the metrics read replaced by known ones.
    r = simulate(Scenario.paper(), K * dT)
    return dataclasses.replace(r, t=t, sigma_e=np.c_[x, np.zeros((K, 2))], omega=np.zeros((K, 3)), u=u,
                               prepare_time=np.full(K, 1e-5), feedback_time=st, status=np.zeros(K, dtype=int),
                               dT=dT)


def test_metrics_on_a_known_run():
    r = _fake_result()
    m = C.case_metrics(r, 20.0)
    assert m["settled"] and m["settling_time_s"] == pytest.approx(r.settling_time())
    assert m["impulse_Nms"] == pytest.approx(2.0 * 50 * 0.1 + 1.0 * 30 * 0.1)
    assert m["peak_thrust_Nm"] == 2.0
    assert m["final_dl_m"] == 0.0
    assert m["standing_thrust_Nm"] == 1.0
    assert m["peak_tm_speed_m_s"] == pytest.approx(3.0)  # the drop 0.3 -> 0 in one step
    assert m["max_dl_step_m"] == pytest.approx(0.3)
    assert m["worst_step_time_us"] == pytest.approx(2010.0)
    # Not settled: counts as the duration.
    r.sigma_e[-1, 0] = 1.0
    m = C.case_metrics(r, 20.0)
    assert not m["settled"] and m["settling_time_s"] == 20.0


def test_random_initial_conditions():
    a = C.random_initial_conditions(50, seed=3)
    b = C.random_initial_conditions(50, seed=3)
    assert all(np.array_equal(x[0], y[0]) and np.array_equal(x[1], y[1]) for x, y in zip(a, b))
    sig = np.array([s for s, _ in a])
    w = np.degrees(np.linalg.norm([w for _, w in a], axis=1))
    assert np.all(np.linalg.norm(sig, axis=1) <= 1.0) and np.all(w <= C.MAX_RATE_DEG_S)
    assert w.max() > 0.8 * C.MAX_RATE_DEG_S
    assert not np.array_equal(a[0][0], C.random_initial_conditions(1, seed=4)[0][0])
    std = C.standard_initial_conditions(3)
    assert len(std) == 4 and not np.any(std[0][0]) and not np.any(std[0][1])


def test_compare_rows_and_tables(tmp_path, rec):
    p = Scenario.paper()
    sc = {"paper": p, "recommended": rec}
    ics = C.standard_initial_conditions(1)
    cr = C.run(sc, ics, 5.0, processes=1, keep_case=0)
    rows = cr.rows
    assert [(r["preset"], r["case"]) for r in rows] == [
        (n, c) for n in sc for c in (0, 1, "median", "worst")]
    assert set(cr.results) == set(sc) and all(r.t.size == 50 for r in cr.results.values())
    # Same as running a case alone.
    alone = C.case_metrics(simulate(p, 5.0, *ics[1]), 5.0)
    assert cr.metrics["paper"][1]["impulse_Nms"] == pytest.approx(alone["impulse_Nms"], rel=1e-12)
    # Two processes give the same numbers (timing aside).
    rows2 = C.compare(sc, ics, 5.0, processes=2)
    for r1, r2 in zip(rows, rows2):
        assert r1["impulse_Nms"] == pytest.approx(r2["impulse_Nms"], rel=1e-12)
    md = C.format_table(rows, "markdown")
    assert md.count("\n") == 3 and "| paper | 2 |" in md
    plain = C.format_table(rows, "plain", "all")
    assert len(plain.splitlines()) == 2 + len(rows)
    with pytest.raises(ValueError):
        C.format_table(rows, "html")
    fig = C.save_overlay_figure(cr.results, tmp_path / "o.png")
    assert fig.stat().st_size > 1000


def test_standard_presets(rec):
    ps = C.standard_presets(rec)
    assert ps["paper"] == Scenario.paper() and ps["recommended"] == rec
    paper = Scenario.paper().to_dict()
    singles = {n: s for n, s in ps.items() if n.startswith("paper + ")}
    assert set(singles) == {f"paper + {k}" for k, v in rec.to_dict().items() if k != "N" and v != paper[k]}
    assert {"paper + S_l", "paper + dl_rate_max", "paper + terminal_riccati", "paper + sigma_eq"} <= set(singles)
    for name, s in singles.items():  # exactly the named field differs from the paper, as in rec
        field = name.removeprefix("paper + ")
        assert {k for k, v in s.to_dict().items() if v != paper[k]} == {field}
        assert s.to_dict()[field] == rec.to_dict()[field]
    assert {s.N for n, s in ps.items() if n.startswith("recommended N")} == {2, 10, 50} - {rec.N}
    assert ps["recommended + track_equilibrium_set"] == dataclasses.replace(rec, track_equilibrium_set=True)


def test_compare_cli_writes_outputs(tmp_path, rec, capsys):
    out = tmp_path / "cmp"
    assert C.run_compare_cli(["--duration", "2", "--cases", "1", "--workers", "1", "--quiet", "--out", str(out)],
                             rec=rec) == 1  # no run settles in 2 s: exit 1, outputs written
    assert Scenario.from_toml(out / "scenario.toml") == Scenario.paper()
    assert Scenario.from_toml(out / "presets" / "recommended.toml") == rec
    assert json.loads((out / "manifest.json").read_text())["command"][:2] == ["tsr-rt", "compare"]
    data = json.loads((out / "compare.json").read_text())
    assert {"paper", "recommended"} <= set(data["presets"]) and len(data["initial_conditions"]) == 2
    assert (out / "compare_overlay.png").stat().st_size > 1000
    assert "recommended" in (out / "compare.md").read_text()
    assert "recommended" in capsys.readouterr().out
