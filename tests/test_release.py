"""Release basics (issue 15, item 1): one version number, the license and its metadata,
py.typed, ``tsr-rt --version``, a BUILD_SHARED_LIBS build and a wheel that works in a fresh
venv (the last two build the C++ library: campaign tier)."""

from __future__ import annotations

import importlib.metadata as md
import re
import subprocess
import sys
import venv
from pathlib import Path

import pytest

import tsr_rt

from cmake_tools import REPO, cmake, configure_and_build, run, tail


def _cmake_version() -> str:
    m = re.search(r"project\(tsr_rt VERSION ([0-9.]+)", (REPO / "CMakeLists.txt").read_text())
    assert m
    return m.group(1)


def test_one_version_number() -> None:
    assert _cmake_version() == "0.2.0"
    assert tsr_rt.__version__ == md.version("tsr_rt") == _cmake_version()
    assert f"## {_cmake_version()}" in (REPO / "CHANGELOG.md").read_text()


def test_license_and_metadata() -> None:
    text = (REPO / "LICENSE").read_text()
    assert text.startswith("BSD 2-Clause License")
    meta = md.metadata("tsr_rt")
    assert meta.get("License-Expression") == "BSD-2-Clause" or meta.get("License") == "BSD-2-Clause"
    files = {str(f) for f in md.files("tsr_rt") or ()}
    assert any(f.endswith("LICENSE") for f in files), sorted(files)[:20]


def test_py_typed_is_shipped() -> None:
    assert (Path(tsr_rt.__file__).parent / "py.typed").is_file()


def test_version_flag(capsys) -> None:
    from tsr_rt.cli import main

    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0
    assert capsys.readouterr().out.strip() == f"tsr-rt {tsr_rt.__version__}"


def test_runtime_dependencies_are_declared() -> None:
    req = " ".join(md.requires("tsr_rt") or [])
    for dep in ("numpy", "matplotlib", "tqdm", "tomli-w"):
        assert dep in req.replace("tomli_w", "tomli-w"), req


@pytest.mark.campaign
def test_shared_library_build(tmp_path: Path) -> None:
    """BUILD_SHARED_LIBS=ON gives libtsr_rt.so; the C consumer links it and runs."""
    build = tmp_path / "shared"
    configure_and_build(REPO, build, "-DCMAKE_BUILD_TYPE=Release", "-DBUILD_SHARED_LIBS=ON")
    prefix = tmp_path / "prefix"
    res = run([cmake(), "--install", build, "--prefix", prefix], timeout=300)
    assert res.returncode == 0, tail(res.stdout)
    libs = list(prefix.glob("lib*/libtsr_rt.so*"))
    assert libs, sorted(str(p) for p in prefix.rglob("*"))
    consumer = tmp_path / "flight_loop"
    configure_and_build(REPO / "examples" / "flight_loop", consumer, "-DCMAKE_BUILD_TYPE=Release",
                        prefixes=(prefix,), only_prefixes=True)
    res = run(["ldd", consumer / "flight_loop"], timeout=60)
    assert "libtsr_rt.so" in res.stdout, res.stdout
    res = run([consumer / "flight_loop", "200"], timeout=300)  # exits 0 once settled
    assert res.returncode == 0 and "settling time: 125.7 s" in res.stdout, res.stdout


@pytest.mark.campaign
def test_wheel_installs_and_runs_in_a_fresh_venv(tmp_path: Path) -> None:
    """`pip wheel .` builds one wheel; installed in a new venv, the package imports, reports
    the version and runs `tsr-rt simulate`."""
    wheels = tmp_path / "wheels"
    res = run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-w", wheels, REPO], timeout=1800)
    assert res.returncode == 0, tail(res.stdout)
    (whl,) = wheels.glob("tsr_rt-*.whl")
    assert f"tsr_rt-{tsr_rt.__version__}-" in whl.name
    env = tmp_path / "venv"
    venv.create(env, with_pip=True)
    py = env / "bin" / "python"
    res = run([py, "-m", "pip", "install", "-q", whl], timeout=1200)
    assert res.returncode == 0, tail(res.stdout)
    res = run([py, "-c", "import tsr_rt, pathlib; print(tsr_rt.__version__); "
                         "print((pathlib.Path(tsr_rt.__file__).parent / 'py.typed').is_file())"],
              timeout=120, cwd=tmp_path)
    assert res.stdout.split() == [tsr_rt.__version__, "True"], res.stdout
    res = run([env / "bin" / "tsr-rt", "simulate", "--duration", "5", "--quiet", "--out", tmp_path / "o"],
              timeout=300, cwd=tmp_path)
    assert res.returncode == 0, res.stdout
    assert (tmp_path / "o" / "manifest.json").is_file()
    subprocess.run([py, "-m", "pip", "--version"], check=True, capture_output=True)
