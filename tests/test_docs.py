"""Documentation (issue 15, item 5): the API reference builds without warnings, the Python
examples run, the README stands on its own (no ../shared), its facts match the code, and the
bench's --record writes a dated results file."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

import tsr_rt
from tsr_rt import _core

from cmake_tools import REPO


def test_api_reference_builds_without_warnings(tmp_path) -> None:
    res = subprocess.run([sys.executable, "-W", "error", "-m", "pdoc", "-o", str(tmp_path), "tsr_rt"],
                         capture_output=True, text=True, cwd=tmp_path, timeout=600)
    assert res.returncode == 0, res.stderr
    assert "Warn" not in res.stderr and "warn" not in res.stdout.lower(), res.stderr
    page = (tmp_path / "tsr_rt" / "scenario.html").read_text()
    assert "kg m^2" in page and "predicted_states" in (tmp_path / "tsr_rt" / "controller.html").read_text()
    assert "tsr_rt" in (REPO / "README.md").read_text().split("## API reference")[1].split("##")[0]


def test_every_scenario_field_has_a_unit() -> None:
    doc = tsr_rt.Scenario.__doc__
    for p in tsr_rt.schema.PARAMS:
        line = next(ln for ln in doc.splitlines() if ln.strip().startswith(f"{p.name}:"))
        assert re.search(r"\[[^\]]+\]$", line.strip()), line
    for name, unit in (("sigma0", "MRP"), ("omega0", "rad/s")):
        assert unit in doc.split(f"{name}:")[1].split("\n    ")[0], name


@pytest.mark.parametrize("script, args, expect", [
    ("own_control_loop.py", ["--duration", "130"], r"settled \(\|x\| < 1e-2 for good\) at 125\.7 s"),
    ("model_mismatch.py", ["--duration", "20"], r"inertia \+20 %"),
    ("montecarlo_dask.py", ["--cases", "2", "--duration", "3", "--workers", "1"], r"success rate"),
])
def test_python_examples_run(script, args, expect, tmp_path) -> None:
    if script == "montecarlo_dask.py":
        pytest.importorskip("distributed", reason="the dask extra (pip install '.[dask]')")
    res = subprocess.run([sys.executable, str(REPO / "examples" / "python" / script), *args],
                         capture_output=True, text=True, cwd=tmp_path, timeout=600)
    assert res.returncode == 0, res.stderr
    assert re.search(expect, res.stdout), res.stdout


def test_readme_stands_alone_and_matches_the_code() -> None:
    readme = (REPO / "README.md").read_text()
    guides = {p.name: p.read_text() for p in (REPO / "docs").glob("*.md")}
    for name, text in {"README.md": readme, **guides}.items():
        assert "../shared" not in text and "NOTES.md" not in text, name
        # Bad rates return the invalid-measurement status; only non-finite input raises.
        assert not re.search(r"rad/s\s+raises", text), name
    assert (REPO / "docs" / "paper.md").is_file() and "docs/paper.md" in readme
    # Every guide is linked from the README, and every docs/ link there exists.
    for name in guides:
        assert f"docs/{name}" in readme, name
    for link in re.findall(r"\(docs/([\w.-]+\.md)\)", readme):
        assert link in guides, link
    c = tsr_rt.Controller(tsr_rt.Scenario.paper())
    _, info = c.step([0, 0, 0], [0, 11.0, 0])
    assert info.status == 4
    # The memory table of docs/validation.md is tsr_rt_memsize on this code.
    rows = re.findall(r"^\| (\d+)(?: \(paper\))? \| (dense|stagewise) \| (\d+) \| (\d+) \| (\d+) \|$",
                      guides["validation.md"], re.M)
    assert len(rows) == 5, rows
    for n, _, plain, rate, dense in rows:
        assert _core.capi_memsize({"N": int(n)}) == int(plain)
        assert _core.capi_memsize({"N": int(n), "dl_rate_max": 0.1}) == int(rate)
        assert _core.capi_memsize({"N": int(n), "qp_path": 1}) == int(dense)
    # The C header's call sequence calls tsr_rt_create with its four arguments.
    header = (REPO / "cpp" / "include" / "tsr_rt" / "tsr_rt.h").read_text()
    for call in re.findall(r"tsr_rt_create\(([^;]*)\);", header.split("#ifndef")[0]):
        assert call.count(",") == 3, call


def test_ci_runs_the_readmes_test_commands_and_they_install_the_targets_tools() -> None:
    """.ci/run runs the README's two test commands verbatim, and the campaign command installs
    every Debian package the flight targets need (targets.toolchain.APT_PACKAGES)."""
    from targets.toolchain import APT_PACKAGES

    readme = (REPO / "README.md").read_text()
    ci = (REPO / ".ci" / "run").read_text()
    commands = [ln.strip() for ln in readme.splitlines() if ln.startswith("    apt-get ")]
    campaign = [c for c in commands if "-m campaign" in c]
    assert len(campaign) == 1, commands
    assert any("pip install \".[test]\" && python -m pytest" in c for c in commands), commands
    for c in commands[:2]:
        assert c in ci, c
    assert campaign[0] in ci
    missing = [p for p in APT_PACKAGES if f" {p} " not in campaign[0]]
    assert missing == [], missing


# ---------------------------------------------------------------------------------------------
def test_bench_record_writes_a_dated_results_file(tmp_path, capsys) -> None:
    """`python -m bench all --record` (parsed here, not run: that is minutes of timing) copies its
    results.md to bench/results/all-YYYY-MM-DD.md with the command, never over an earlier one."""
    from bench import __main__ as bench_main, report

    with pytest.raises(SystemExit) as e:
        bench_main.main(["all", "--record", "--help"])
    assert e.value.code == 0 and "--record" in capsys.readouterr().out
    assert report.RESULTS == REPO / "bench" / "results"
    res = {"machine": {"date": "2026-12-21T09:30:00+00:00"}, "command": "python -m bench all --record",
           "wall_s": 149.2}
    text = "# tsr_rt bench\n\nMachine: ...\n\n## Targets\n"
    first = report.record(res, text, "all", tmp_path)
    second = report.record(res, text, "all", tmp_path)
    assert (first.name, second.name) == ("all-2026-12-21.md", "all-2026-12-21-2.md")
    assert first.read_text() == ("# tsr_rt bench\n\nPrinted by `python -m bench all --record` (149 s wall).\n\n"
                                 "Machine: ...\n\n## Targets\n")
