"""The flight-software path: install the C++ package to a prefix, build examples/flight_loop
against the install tree (find_package(tsr_rt)), run it, and compare its settling time with
tsr_rt.simulate on the same scenario."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

import tsr_rt

from cmake_tools import REPO, cmake, configure_and_build, prefix_path, run, tail


@pytest.fixture(scope="module")
def install_tree(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("install")
    build, prefix = root / "build", root / "prefix"
    configure_and_build(REPO, build, "-DCMAKE_BUILD_TYPE=Release", "-DTSR_RT_WERROR=ON",
                        "-DCMAKE_PREFIX_PATH=" + prefix_path())
    res = run([cmake(), "--install", build, "--prefix", prefix], timeout=300)
    assert res.returncode == 0, tail(res.stdout)
    return prefix


def test_install_tree_layout(install_tree: Path) -> None:
    for rel in ("include/tsr_rt/tsr_rt.h", "include/tsr_rt/controller.hpp", "include/tsr_model.h",
                "include/tsr_model_layout.h", "lib/cmake/tsr_rt/tsr_rtConfig.cmake"):
        assert (install_tree / rel).is_file() or (install_tree / rel.replace("lib/", "lib64/")).is_file(), rel
    assert list(install_tree.glob("lib*/libtsr_rt.a")), "static library not installed"


def test_flight_loop_against_install_tree(install_tree: Path, tmp_path: Path) -> None:
    build = tmp_path / "flight_loop"
    configure_and_build(REPO / "examples" / "flight_loop", build, "-DCMAKE_BUILD_TYPE=Release",
                        "-DCMAKE_PREFIX_PATH=" + prefix_path(install_tree))
    res = run([build / "flight_loop", "200"], timeout=600)
    print(res.stdout)
    assert res.returncode == 0, res.stdout
    m = re.search(r"settling time: ([0-9.]+) s", res.stdout)
    assert m, res.stdout
    t_c = float(m.group(1))
    assert re.search(r"worst step time: [0-9.]+ us", res.stdout)
    t_py = tsr_rt.simulate(tsr_rt.Scenario.paper(), duration=200.0).settling_time()
    print(f"settling: flight_loop {t_c:.1f} s, tsr-rt simulate {t_py:.1f} s")
    assert abs(t_c - t_py) <= 1.0
