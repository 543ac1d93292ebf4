"""The fault campaign (tsr_rt.studies.faults): every fault kind reaches the plant, the
measurements or the controller as the schedule says, the bounds hold, and a reset with a
restore is the run without a reset, bit for bit."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import tsr_rt
from tsr_rt.studies.faults import KINDS, draw_fault, run_fault_case
from tsr_rt.studies.faults.fly import fly
from tsr_rt.studies.montecarlo.draw import Perturbations, draw_case


@pytest.fixture(scope="module")
def cases() -> list[dict]:
    base = tsr_rt.Scenario.recommended().to_dict()
    return [run_fault_case(base, 7, i, Perturbations().to_dict(), duration=60.0) for i in range(len(KINDS))]


def test_every_kind_runs_in_bounds_and_finite(cases) -> None:
    assert [c["kind"] for c in cases] == list(KINDS)
    for c in cases:
        assert "error" not in c, c
        for run in (c["fault_run"], c["baseline"]):
            assert run["in_bounds"] and run["finite"], c


def test_a_reset_with_a_restore_is_the_run_without_one_and_a_cold_start_is_not(cases) -> None:
    by = {c["kind"]: c for c in cases}
    assert by["reset_restore"]["identical_to_baseline"]
    assert not by["reset_cold"]["identical_to_baseline"]
    # An outage is flown on the prediction for up to max_predicted_samples, then the safe control.
    n, cap = by["nav_outage"]["fault"]["length"], tsr_rt.Scenario.recommended().max_predicted_samples
    st = by["nav_outage"]["fault_run"]["statuses"]
    assert st.get("6", 0) == min(n, cap) and st.get("7", 0) == max(0, n - cap), (n, st)


@pytest.mark.parametrize("kind", ["thruster_lost", "thruster_derated", "tm_stuck"])
def test_an_actuator_fault_reaches_the_plant_at_onset_and_the_controller_after_detection(kind) -> None:
    s = tsr_rt.Scenario.recommended()
    p = Perturbations()
    index = next(i for i in range(100) if KINDS[i % len(KINDS)] == kind and draw_fault(3, i, s.dT).detection > 0)
    f = draw_fault(3, index, s.dT)
    rec = fly(s, draw_case(s, 3, index, p), p, f, 80.0, 20)
    k0, k1 = f.onset, f.onset + f.detection
    if kind == "tm_stuck":
        end = f.onset + f.length
        assert np.all(rec["u_plant"][k0:end, 0] == rec["u_plant"][k0, 0])
        if f.detection < f.length:
            assert np.all(rec["u"][k1:min(end + f.detection, rec["u"].shape[0]), 0] == rec["u_plant"][k0, 0])
        return
    a = 1 + f.axis
    lim = f.factor * s.u_max[a]
    assert np.all(np.abs(rec["u_plant"][k0:, a]) <= lim)  # the plant gets no more from onset on
    assert np.all(np.abs(rec["u"][k1:, a]) <= lim + 1e-12)  # told: the controller asks no more


def test_the_command_writes_its_table_json_and_figure(tmp_path) -> None:
    res = subprocess.run([sys.executable, "-m", "tsr_rt.studies.faults", "--cases", "9", "--duration", "30",
                          "--workers", "1", "--quiet", "--out", str(tmp_path)], capture_output=True, text=True,
                         timeout=600)
    assert res.returncode == 0, res.stderr
    assert "| reset_restore | 1 |" in res.stdout
    for name in ("faults.json", "faults.md", "settling_fault_vs_none.png", "manifest.json"):
        assert (tmp_path / name).is_file(), name
