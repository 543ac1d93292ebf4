"""The command line and its outputs (issue 15, items 2 and 3): one vocabulary, strict values
with one-line errors naming the flag and its range, exit statuses, progress and --quiet,
valid JSON, scenario.toml and manifest.json in every output folder, `scenario --write`."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

import tsr_rt
from tsr_rt import Scenario, rotations
from tsr_rt.cli import main


def _err(capsys) -> str:
    return capsys.readouterr().err.strip()


def _exit(argv: list[str]) -> int:
    try:
        return main(argv)
    except SystemExit as e:  # argparse errors
        return int(e.code)


@pytest.mark.parametrize("argv, flag, text", [
    (["montecarlo", "--inertia-rel", "-1"], "--inertia-rel", "0 <= value < 1"),
    (["montecarlo", "--random-attitude", "maybe"], "--random-attitude", "true or false"),
    (["montecarlo", "--workers", "0"], "--workers", "1 <= value <= 1024"),
    (["compare", "--workers", "0"], "--workers", "1 <= value <= 1024"),
    (["simulate", "--duration", "inf"], "--duration", "0 < value <= 86400 s"),
    (["simulate", "--duration", "1e9"], "--duration", "0 < value <= 86400 s"),
    (["montecarlo", "--duration", "nan"], "--duration", "0 < value <= 86400 s"),
    (["compare", "--cases", "-1"], "--cases", "0 <= value <= 100000"),
    (["montecarlo", "--tension-direction-deg", "200"], "--tension-direction-deg", "<= 180 deg"),
    (["simulate", "--rate0-deg-s", "1,x,2"], "--rate0-deg-s", "three finite numbers"),
])
def test_bad_values_are_one_line_naming_flag_and_range(argv, flag, text, capsys) -> None:
    assert _exit(argv) == 2
    err = _err(capsys)
    assert len(err.splitlines()) == 1, err
    assert f"argument {flag}" in err and text in err, err


def test_one_parallelism_flag(capsys) -> None:
    assert _exit(["compare", "--processes", "1"]) == 2
    assert "--processes" in _err(capsys)


def test_one_preset_vocabulary(tmp_path, capsys) -> None:
    """Every subcommand takes --scenario paper|recommended|tether_only|FILE; an unknown name says so."""
    from tsr_rt import cli_args

    assert set(cli_args.PRESETS) == {"paper", "recommended", "tether_only"}
    for cmd in ("simulate", "scenario", "montecarlo", "faults"):
        assert _exit([cmd, "--scenario", "nosuch", "--out", str(tmp_path)] if cmd != "scenario"
                     else [cmd, "--scenario", "nosuch"]) == 2
        err = _err(capsys)
        assert len(err.splitlines()) == 1 and "neither a preset (paper, recommended, tether_only)" in err, err
    out = tmp_path / "mc"
    rc = _exit(["montecarlo", "--scenario", "recommended", "--cases", "1", "--duration", "150",
                "--workers", "1", "--rate-max-deg", "0", "--random-attitude", "no", "--quiet", "--out", str(out)])
    assert rc == 0, _err(capsys)
    assert Scenario.from_toml(out / "scenario.toml") == Scenario.recommended()


def test_help_has_units_and_no_rst(capsys) -> None:
    with pytest.raises(SystemExit):
        main(["--help"])
    top = capsys.readouterr().out
    assert "``" not in top
    for cmd in ("simulate", "montecarlo", "compare"):
        with pytest.raises(SystemExit):
            main([cmd, "--help"])
        text = capsys.readouterr().out
        assert "[s]" in text and "--quiet" in text, text
    with pytest.raises(SystemExit):
        main(["montecarlo", "--help"])
    text = capsys.readouterr().out
    assert "[m]" in text and "[deg/s]" in text and "[rad/s]" in text


def test_montecarlo_exit_status(tmp_path, capsys, monkeypatch) -> None:
    """Nothing succeeded: exit 1 (outputs still written); a case that raised: exit 1."""
    out = tmp_path / "none"
    rc = _exit(["montecarlo", "--cases", "2", "--duration", "2", "--workers", "1", "--quiet", "--out", str(out)])
    assert rc == 1 and "no case succeeded" in _err(capsys)
    assert (out / "campaign.json").is_file()
    from tsr_rt.studies.montecarlo import run as mc_run

    def broken(*a, **k):
        raise RuntimeError("drawn case cannot run")

    monkeypatch.setattr(mc_run, "draw_case", broken)  # workers 1: the cases run in this process
    out = tmp_path / "raised"
    rc = _exit(["montecarlo", "--cases", "1", "--duration", "2", "--workers", "1", "--quiet", "--out", str(out)])
    err = _err(capsys)
    assert rc == 1 and "raised" in err, err
    data = json.loads((out / "campaign.json").read_text())  # strict JSON: no NaN
    assert data["summary"]["errors"] == 1


def test_simulate_outputs_valid_json_manifest_and_scenario(tmp_path, capsys) -> None:
    out = tmp_path / "sim"
    assert _exit(["simulate", "--duration", "3", "--out", str(out), "--quiet"]) == 0
    assert _err(capsys) == ""  # --quiet: no progress bar
    text = (out / "summary.json").read_text()
    assert "NaN" not in text
    assert json.loads(text, parse_constant=lambda c: pytest.fail(f"not JSON: {c}"))["settling_time_s"] is None
    man = json.loads((out / "manifest.json").read_text())
    assert man["tsr_rt_version"] == tsr_rt.__version__
    assert man["command"] == ["tsr-rt", "simulate", "--duration", "3", "--out", str(out), "--quiet"]
    assert "date" in man and "commit" in man
    assert Scenario.from_toml(out / "scenario.toml") == Scenario.paper()


def test_simulate_runs_the_batch_loop_with_and_without_the_bar(tmp_path, capsys, monkeypatch) -> None:
    """Both run the batch C++ loop (no on_step): --quiet in one call, the bar's run in chunks
    that move it; the two runs are the same, array for array, and the stepped loop's too."""
    import importlib

    sim = importlib.import_module("tsr_rt.sim.simulate")  # the module (the package exports the function)
    seen, calls = [], []
    real, batch = sim.simulate, sim._run_batch
    monkeypatch.setattr(sim, "simulate", lambda *a, **kw: seen.append((kw.get("on_step"), kw.get("progress")))
                        or real(*a, **kw))
    monkeypatch.setattr(sim, "_run_batch", lambda *a, **kw: calls.append(a[-1]) or batch(*a, **kw))
    for flag, out in (("--quiet", tmp_path / "q"), (None, tmp_path / "bar")):
        assert _exit(["simulate", "--duration", "2", "--out", str(out), *([flag] if flag else [])]) == 0
    assert seen[0] == (None, None) and seen[1][0] is None and callable(seen[1][1])
    assert calls[0] is None and callable(calls[1])  # both took the batch loop
    capsys.readouterr()
    quiet, chunked = np.load(tmp_path / "q" / "result.npz"), np.load(tmp_path / "bar" / "result.npz")
    stepped = tsr_rt.simulate(Scenario.paper(), duration=2.0, on_step=lambda _k: None)
    assert sorted(quiet.files) == sorted(chunked.files)
    for name in quiet.files:
        if "time" not in name:  # the step timings are measured, not computed
            np.testing.assert_array_equal(quiet[name], chunked[name], err_msg=name)
    for name in ("u", "sigma", "omega", "status", "qp_iterations"):
        np.testing.assert_array_equal(quiet[name], getattr(stepped, name), err_msg=name)


def test_simulate_progress_chunks_give_the_one_call_run() -> None:
    """simulate(progress=...) runs the batch loop in ~1 % chunks: the counts rise to K, and the
    run (a tension profile and navigation noise included) is the one-call run, bit for bit."""
    from tsr_rt.studies.montecarlo.draw import Navigation, Perturbations

    s = dataclasses.replace(Scenario.recommended(),
                            tension_profile=[{"type": "step", "start": 3.0, "T": [0.0, 60.0, 5.0]}])
    done: list[int] = []
    nav = lambda: Navigation(3, Perturbations())  # noqa: E731
    one = tsr_rt.simulate(s, duration=10.0, measurement=nav())
    chunked = tsr_rt.simulate(s, duration=10.0, measurement=nav(), progress=done.append)
    assert done == sorted(done) and done[-1] == 100 and len(done) == 100
    for name in ("u", "sigma", "omega", "status", "qp_iterations", "sigma_eq_t", "cost", "slack"):
        np.testing.assert_array_equal(getattr(one, name), getattr(chunked, name), err_msg=name)


def test_simulate_initial_state_flags_and_toml(tmp_path, capsys) -> None:
    out = tmp_path / "s"
    assert _exit(["simulate", "--duration", "1", "--quiet", "--out", str(out),
                  "--euler0-deg", "10,20,30", "--rate0-deg-s", "1,2,3"]) == 0
    res = tsr_rt.SimResult.load(out / "result.npz")
    np.testing.assert_allclose(res.euler_deg[0], [10, 20, 30], atol=1e-9)
    np.testing.assert_allclose(np.degrees(res.omega[0]), [1, 2, 3], atol=1e-12)
    back = Scenario.from_toml(out / "scenario.toml")  # the initial state is recorded
    np.testing.assert_allclose(back.omega0, np.radians([1, 2, 3]))
    p = tmp_path / "ic.toml"
    p.write_text("euler0_deg = [10.0, 20.0, 30.0]\nomega0 = [0.01, 0.0, 0.0]\n")
    s = Scenario.from_toml(p)
    np.testing.assert_allclose(rotations.to_euler123(s.sigma0), np.radians([10, 20, 30]))
    r = tsr_rt.simulate(s, duration=0.2)
    np.testing.assert_allclose(r.omega[0], [0.01, 0, 0])
    p.write_text("euler0_deg = [1.0, 2.0, 3.0]\nsigma0 = [0.0, 0.0, 0.0]\n")
    with pytest.raises(ValueError, match="ic.toml: Scenario: give sigma0 or euler0_deg, not both"):
        Scenario.from_toml(p)
    assert "sigma0" not in {p.name for p in tsr_rt.schema.PARAMS}  # simulator fields, not parameters


def test_progress_bar_with_eta(tmp_path, capsys) -> None:
    from tsr_rt.progress import bar

    import io

    buf = io.StringIO()
    with bar(10, "demo", stream=buf, delay=0) as b:
        for _ in range(10):
            b.update(1)
    assert "demo" in buf.getvalue() and "10/10" in buf.getvalue() and "<" in buf.getvalue()
    src = (Path(tsr_rt.__file__).parent / "studies" / "montecarlo" / "report.py").read_text()
    assert "class Progress" not in src  # no hand-written bar


def test_scenario_write_round_trip(tmp_path, capsys) -> None:
    for preset in ("paper", "recommended"):
        f = tmp_path / f"{preset}.toml"
        assert _exit(["scenario", "--scenario", preset, "--write", str(f)]) == 0
        tomllib.loads(f.read_text())
        assert Scenario.from_toml(f) == getattr(Scenario, preset)()
    s = dataclasses.replace(Scenario.paper(), tension_profile=[{"type": "step", "start": 5.0, "magnitude": 40.0}],
                            omega0=[0.01, 0.02, 0.0])
    s.to_toml(tmp_path / "t.toml")
    f = tmp_path / "again.toml"
    assert _exit(["scenario", "--scenario", str(tmp_path / "t.toml"), "--write", str(f)]) == 0
    assert Scenario.from_toml(f) == s
    capsys.readouterr()
    assert _exit(["scenario"]) == 0
    tomllib.loads(capsys.readouterr().out)  # the printout is TOML too (equilibria as comments)


def test_to_toml_uses_tomli_w() -> None:
    src = (Path(tsr_rt.__file__).parent / "scenario.py").read_text()
    assert "tomli_w.dumps" in src and "def _toml_value" not in src


def test_toml_errors_name_the_file(tmp_path) -> None:
    p = tmp_path / "broken.toml"
    p.write_text("N = [\n")
    with pytest.raises(ValueError, match=r"broken\.toml: not valid TOML"):
        Scenario.from_toml(p)
    p.write_text('sigma_eq = "computd"\n')
    with pytest.raises(ValueError, match=r"broken\.toml: Scenario\.sigma_eq must be an MRP"):
        Scenario.from_toml(p)
    with pytest.raises(ValueError, match=r'None or "computed"'):
        Scenario(sigma_eq="computd")


def test_console_script_exit_status(tmp_path) -> None:
    res = subprocess.run([sys.executable, "-m", "tsr_rt", "simulate", "--duration", "-1"],
                         capture_output=True, text=True)
    assert res.returncode == 2 and len(res.stderr.strip().splitlines()) == 1, res.stderr
