"""Monte Carlo campaign (tsr_rt.studies.montecarlo): reproducible cases, identical statistics on local
processes and on a local Dask cluster, outputs.

The Dask part needs the optional extra ``dask[distributed]``; without it that test is skipped
with a message. Short durations keep this fast: the full 1,000-case campaign is run by
``tsr-rt montecarlo`` (docs/simulation.md), not here.
"""

from __future__ import annotations

import dataclasses
import io
import json
import math
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

import numpy as np
import pytest

from tsr_rt import Scenario
from tsr_rt.studies.montecarlo import (DETERMINISTIC_KEYS, Perturbations, draw_case, run_campaign, run_case,
                               run_montecarlo_cli, summarize)

K = 8
SEED = 1234
DURATION = 120.0   # s: short (most cases are still detumbling): what matters is agreement
SUBSTEPS = 10

# Everything a case reports except what the clock measures.
TIMING = ("worst_step_time_us", "median_step_time_us", "p99_step_time_us", "wall_time_s")


def strip(cases):
    return [{k: v for k, v in c.items() if k not in TIMING} for c in cases]


@pytest.fixture(scope="module")
def local(paper):
    return run_campaign(paper, K, SEED, duration=DURATION, plant_substeps=SUBSTEPS, max_workers=2,
                        progress=False)


def test_draws_are_pure_and_perturbed(paper):
    p = Perturbations()
    a, b = draw_case(paper, SEED, 5, p), draw_case(paper, SEED, 5, p)
    for k in ("J", "C", "T", "sigma0", "omega0"):
        np.testing.assert_array_equal(a[k], b[k])
    assert a["noise_seed"] == b["noise_seed"]
    c = draw_case(paper, SEED, 6, p)
    assert not np.array_equal(a["J"], c["J"]) and not np.array_equal(a["omega0"], c["omega0"])
    assert not np.array_equal(draw_case(paper, SEED + 1, 5, p)["J"], a["J"])
    J0 = np.array(paper.J)
    for i in range(200):
        d = draw_case(paper, SEED, i, p)
        J, ev = d["J"], np.linalg.eigvalsh(d["J"])
        assert ev[0] > 0 and 2 * ev.max() <= ev.sum()                  # PD and physical
        ratio = np.diag(J) / np.diag(J0)
        assert np.all(ratio >= 0.8 - 1e-12) and np.all(ratio <= 1.2 + 1e-12)
        assert np.all(np.abs(d["C"] - paper.C) <= 0.05 + 1e-12)
        assert np.all(np.abs(np.degrees(d["omega0"])) <= 10.0)
        assert np.linalg.norm(d["sigma0"]) <= 1.0 + 1e-12
        assert 0.8 <= d["T_scale"] <= 1.2 and 0.0 <= d["tilt_deg"] <= 5.0
        assert np.linalg.norm(d["T"]) == pytest.approx(d["T_scale"] * 75.0)
    # switched off: the nominal plant
    z = draw_case(paper, SEED, 3, Perturbations(inertia_rel=0, inertia_products_rel=0, capture_point_m=0,
                                                tension_magnitude_rel=0, tension_direction_deg=0))
    np.testing.assert_array_equal(z["J"], paper.J)
    np.testing.assert_array_equal(z["C"], paper.C)
    np.testing.assert_allclose(z["T"], paper.T, atol=1e-12)


def test_case_is_a_pure_function(paper):
    a = run_case(paper.to_dict(), SEED, 2, Perturbations().to_dict(), 30.0, SUBSTEPS)
    b = run_case(paper.to_dict(), SEED, 2, Perturbations().to_dict(), 30.0, SUBSTEPS)
    assert strip([a]) == strip([b])
    assert "error" not in a and a["finite"] and a["in_bounds"] and a["nonzero_status_steps"] == 0


def test_campaign_reproducible_and_executor_independent(paper, local):
    assert [c["index"] for c in local.cases] == list(range(K))
    again = run_campaign(paper, K, SEED, ThreadPoolExecutor(max_workers=2), duration=DURATION,
                         plant_substeps=SUBSTEPS, progress=False)
    assert strip(again.cases) == strip(local.cases)
    assert again.deterministic_summary() == local.deterministic_summary()
    with ProcessPoolExecutor(max_workers=1) as ex:  # a caller's executor, one worker: other order
        one = run_campaign(paper, K, SEED, ex, duration=DURATION, plant_substeps=SUBSTEPS, progress=False)
    assert strip(one.cases) == strip(local.cases)
    other = run_campaign(paper, 3, SEED + 1, duration=DURATION, plant_substeps=SUBSTEPS, max_workers=2,
                         progress=False)
    assert strip(other.cases) != strip(local.cases[:3])
    s = local.summary
    print(f"\nK={K}: success {s['success']}/{K}, settling p50 {s['settling_p50_s']} s, "
          f"peak thrust {s['peak_thrust_max_Nm']:.2f} N m, worst step {s['worst_step_time_us']:.0f} us")


def test_dask_gives_identical_statistics(paper, local):
    try:
        from tsr_rt.studies.montecarlo import dask_executor
        import distributed  # noqa: F401
    except ImportError:
        pytest.skip("dask[distributed] is not installed (pip install 'dask[distributed]'): "
                    "the Dask engine is not tested")
    with dask_executor(n_workers=2) as ex:
        d = run_campaign(paper, K, SEED, ex, duration=DURATION, plant_substeps=SUBSTEPS, progress=False,
                         engine="dask")
    assert d.config["engine"] == "dask"
    assert d.deterministic_summary() == local.deterministic_summary()
    assert strip(d.cases) == strip(local.cases)
    print(f"\ndask LocalCluster(n_workers=2): identical per-case results and statistics "
          f"({d.config['wall_time_s']:.1f} s vs {local.config['wall_time_s']:.1f} s on processes)")


def test_progress_bar(paper):
    buf = io.StringIO()
    run_campaign(paper, 2, SEED, ThreadPoolExecutor(1), duration=1.0, plant_substeps=SUBSTEPS, progress=buf)
    text = buf.getvalue()
    # tqdm: done/total, percentage, elapsed<remaining (the ETA) and the failures so far.
    assert "2/2" in text and "100%" in text and "<" in text and "failed=" in text, text


def test_summary_percentiles_and_failures():
    def case(i, st, ok=True):
        return {"index": i, "success": ok and st is not None, "settling_time_s": st, "nonzero_status_steps": 0,
                "peak_thrust_Nm": 15.0, "final_thrust_Nm": 1.0, "worst_step_time_us": 50.0 + i,
                "median_step_time_us": 10.0}

    cases = [case(i, float(10 * (i + 1))) for i in range(98)] + [case(98, None),
                                                                 {"index": 99, "success": False, "error": "X"}]
    s = summarize(cases)
    assert s["cases"] == 100 and s["success"] == 98 and s["success_rate"] == 0.98
    assert s["settled"] == 98 and s["errors"] == 1
    assert s["settling_p50_s"] == 500.0 and s["settling_p90_s"] == 900.0
    assert math.isinf(s["settling_p99_s"]) and math.isinf(s["settling_max_s"])  # 2 % never settled
    assert s["worst_step_time_us"] == 50.0 + 98
    assert set(DETERMINISTIC_KEYS) <= set(s)


def test_outputs(tmp_path, local):
    table = local.table()
    for row in ("success rate", "settling time p50", "p90", "p99", "max", "peak thrust", "worst step time"):
        assert row in table
    j = json.loads(local.to_json(tmp_path / "c.json").read_text())
    assert j["summary"]["cases"] == K and len(j["cases"]) == K
    assert j["config"]["seed"] == SEED and j["config"]["perturbations"]["inertia_rel"] == 0.2
    figs = local.save_plots(tmp_path)
    assert all(f.exists() and f.stat().st_size > 1000 for f in figs)


def test_cli(tmp_path, capsys):
    out = tmp_path / "mc"
    rc = run_montecarlo_cli(["--cases", "2", "--duration", "2", "--workers", "1", "--out", str(out),
                             "--quiet", "--rate-max-deg", "5", "--random-attitude", "false"])
    assert rc == 1  # no case can settle in 2 s: nothing succeeded (the outputs are still written)
    j = json.loads((out / "campaign.json").read_text())
    assert j["config"]["perturbations"]["rate_max_deg"] == 5.0
    assert j["config"]["perturbations"]["random_attitude"] is False
    assert all(c["initial_sigma"] == [0.0, 0.0, 0.0] for c in j["cases"])
    assert (out / "settling_hist.png").exists() and (out / "table.txt").exists()
    assert "success rate" in capsys.readouterr().out


def test_bad_arguments(paper):
    with pytest.raises(ValueError, match="K must be a positive integer"):
        run_campaign(paper, 0, 1)
    with pytest.raises(ValueError, match="duration"):
        run_campaign(paper, 1, 1, duration=float("nan"))
    with pytest.raises(ValueError, match="physical inertia"):
        draw_case(paper, 1, 0, dataclasses.replace(Perturbations(), inertia_products_rel=1e3))
