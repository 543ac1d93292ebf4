"""Release basics (issue 15, item 1): one version number, the license and its metadata,
py.typed, ``tsr-rt --version``, a BUILD_SHARED_LIBS build, and the sdist and its manylinux
wheel working in fresh venvs (the last two build the C++ library: campaign tier)."""

from __future__ import annotations

import importlib.metadata as md
import re
import sys
import tarfile
import venv
import zipfile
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


def _fresh_venv(where: Path) -> Path:
    """A new venv with pip; returns its python."""
    venv.create(where, with_pip=True)
    return where / "bin" / "python"


@pytest.mark.campaign
def test_sdist_and_manylinux_wheel_install_and_run_in_fresh_venvs(tmp_path: Path) -> None:
    """The release path, one compile: the sdist (scikit-build-core's PEP 517 hook, in a venv of
    its own), `pip wheel` of that sdist (unpacked outside any git tree: it builds without git),
    `auditwheel repair` of the wheel to a manylinux one, and that wheel installed in a fresh
    venv, where the package imports, reports the version and runs `tsr-rt simulate`."""
    tool = _fresh_venv(tmp_path / "sdist-venv")
    res = run([tool, "-m", "pip", "install", "-q", "scikit-build-core>=0.11"], timeout=600)
    assert res.returncode == 0, tail(res.stdout)
    dist = tmp_path / "dist"
    res = run([tool, "-c", f"import scikit_build_core.build as b; print(b.build_sdist({str(dist)!r}))"], timeout=600,
              cwd=REPO)
    assert res.returncode == 0, tail(res.stdout)
    (sdist,) = dist.glob("tsr_rt-*.tar.gz")
    assert sdist.name == f"tsr_rt-{tsr_rt.__version__}.tar.gz"
    with tarfile.open(sdist) as tar:
        names = {n.split("/", 1)[1] for n in tar.getnames() if "/" in n}
    assert {"CMakeLists.txt", "pyproject.toml", "LICENSE", "cpp/generated/tsr_model.c"} <= names, sorted(names)[:40]
    assert not any(n == ".git" or n.startswith((".git/", "build/")) for n in names), sorted(names)[:40]

    wheels = tmp_path / "wheels"
    res = run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-w", wheels, sdist], timeout=1800, cwd=tmp_path)
    assert res.returncode == 0, tail(res.stdout)
    (whl,) = wheels.glob("tsr_rt-*.whl")
    repaired = tmp_path / "repaired"
    res = run([sys.executable, "-m", "auditwheel", "repair", "-w", repaired, whl], timeout=600, cwd=tmp_path)
    assert res.returncode == 0, tail(res.stdout)
    (manylinux,) = repaired.glob("tsr_rt-*.whl")
    platform = manylinux.name.removesuffix(".whl").split("-")[-1]
    assert platform.startswith("manylinux_") and platform.endswith("_x86_64"), manylinux.name
    print(f"\n{sdist.name} -> {manylinux.name}")
    with zipfile.ZipFile(manylinux) as z:
        names = z.namelist()
    # The product wheel: the extensions (double and float), and no test bindings.
    assert any(n.startswith("tsr_rt/_core.") for n in names), names
    assert any(n.startswith("tsr_rt/_core_f32.") for n in names), names
    assert not any(n.startswith("tsr_rt/_testing") for n in names), [n for n in names if "_testing" in n]

    py = _fresh_venv(tmp_path / "venv")
    res = run([py, "-m", "pip", "install", "-q", manylinux], timeout=1200)
    assert res.returncode == 0, tail(res.stdout)
    res = run([py, "-c", "import tsr_rt, pathlib; print(tsr_rt.__version__); "
                         "print((pathlib.Path(tsr_rt.__file__).parent / 'py.typed').is_file())"],
              timeout=120, cwd=tmp_path)
    assert res.stdout.split() == [tsr_rt.__version__, "True"], res.stdout
    res = run([tmp_path / "venv" / "bin" / "tsr-rt", "simulate", "--duration", "5", "--quiet", "--precision", "float32",
               "--out", tmp_path / "o"], timeout=300, cwd=tmp_path)
    assert res.returncode == 0, res.stdout
    assert (tmp_path / "o" / "manifest.json").is_file()
