"""Simulation outputs (issue 15, item 4): Controller.predicted_states(), Fig. 4 against the
moving equilibrium, the prediction overlay, integer histogram axes, no global backend switch."""

from __future__ import annotations

import dataclasses
import subprocess
import sys

import numpy as np
import pytest

import tsr_rt
from tsr_rt import Controller, Scenario, simulate


def test_predicted_states(paper) -> None:
    c = Controller(paper)
    assert c.predicted_states() is None  # no feedback yet
    s0, w0 = np.array([0.1, -0.2, 0.05]), np.array([0.01, 0.02, -0.01])
    u, info = c.step(s0, w0)
    X = c.predicted_states()
    assert X.shape == (paper.N + 1, 6)
    np.testing.assert_array_equal(X[0], info.x)
    # x(1) is where the plant goes under the applied control: the closed loop's next sample.
    res = simulate(paper, duration=0.2, sigma0=s0, omega0=w0, record_prediction=True)
    np.testing.assert_allclose(res.predicted[0, 1, 3:], res.omega[1], atol=1e-8)
    np.testing.assert_allclose(res.predicted[0, 1, :3], res.sigma_e[1], atol=1e-8)
    assert np.all(np.abs(np.linalg.norm(X[:, :3], axis=1)) <= 1.0)
    c.reset()
    assert c.predicted_states() is None
    c.step(s0, np.array([0.0, 50.0, 0.0]))  # invalid measurement: no prediction
    assert c.predicted_states() is None


def test_fig4_follows_the_moving_equilibrium(paper, tmp_path) -> None:
    from tsr_rt import plots

    s = dataclasses.replace(paper, sigma_eq=None, tension_profile=[
        {"type": "direction", "start": 1.0, "end": 2.0, "direction": [0.3, 1.0, 0.0]}])
    res = simulate(s, duration=3.0)
    eq = plots.equilibrium_euler_deg(res)
    assert np.ptp(eq[:, 2]) > 5.0  # the equilibrium moved by degrees
    captured = []
    orig = plots.Figure

    class Spy(orig):  # type: ignore[misc, valid-type]
        def savefig(self, path, **kw):
            captured.append((path, self))
            return super().savefig(path, **kw)

    plots.Figure = Spy
    try:
        plots.save_figures(res, tmp_path)
    finally:
        plots.Figure = orig
    fig4 = captured[0][1]
    dashed = [ln for ln in fig4.axes[0].get_lines() if ln.get_linestyle() == "--"]
    assert len(dashed) == 3
    np.testing.assert_allclose(dashed[2].get_ydata(), eq[:, 2])


def test_prediction_overlay(paper, tmp_path) -> None:
    from tsr_rt.plots import save_figures

    res = simulate(paper, duration=6.0, record_prediction=True)
    assert res.predicted.shape == (60, paper.N + 1, 6)
    paths = save_figures(res, tmp_path, prediction=True)
    assert len(paths) == 5
    with pytest.raises(ValueError, match="record_prediction"):
        save_figures(simulate(paper, duration=1.0), tmp_path, prediction=True)


def test_no_global_backend_switch_and_integer_histograms(tmp_path) -> None:
    code = f"""
import matplotlib
matplotlib.use("svg")
import tsr_rt
from tsr_rt.plots import save_figures
from tsr_rt.studies.montecarlo import run_campaign
from tsr_rt.studies.compare import save_overlay_figure
res = tsr_rt.simulate(tsr_rt.Scenario.paper(), duration=1.0)
save_figures(res, {str(tmp_path)!r})
save_overlay_figure({{"paper": res}}, {str(tmp_path / 'o.png')!r})
camp = run_campaign(tsr_rt.Scenario.paper(), 3, 1, duration=1.0, plant_substeps=2, max_workers=1, progress=False)
from matplotlib.figure import Figure
import matplotlib.ticker as mt
seen = []
orig = Figure.savefig
def spy(self, *a, **k):
    seen.append(self)
    return orig(self, *a, **k)
Figure.savefig = spy
camp.save_plots({str(tmp_path)!r})
for f in seen:
    loc = f.axes[0].yaxis.get_major_locator()
    assert isinstance(loc, mt.MaxNLocator) and loc._integer, loc
    ticks = f.axes[0].get_yticks()
    assert all(float(t).is_integer() for t in ticks), ticks
print(matplotlib.get_backend())
"""
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip().endswith("svg"), res.stdout
