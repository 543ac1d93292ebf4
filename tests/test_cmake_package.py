"""The installed CMake package, as flight software consumes it: `cmake --install` of the shared
build (conftest.install_prefix), then two consumers configured with nothing but
CMAKE_PREFIX_PATH=<prefix> and `find_package(tsr_rt CONFIG REQUIRED ...)`:

* examples/flight_loop (C, tsr_rt.h) with Eigen made unfindable: the C API needs no Eigen.
  It runs the paper scenario on a plant of its own; its settling time matches tsr-rt simulate.
* examples/cpp_consumer (C++, tsr_rt::Controller): tsr_rtConfig.cmake finds Eigen the way the
  library's build did. Its controls match the Python binding's bit for bit on the same inputs.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

import tsr_rt

from cmake_tools import REPO, configure_and_build, run


def test_install_tree_layout(install_prefix: Path) -> None:
    for rel in ("include/tsr_rt/tsr_rt.h", "include/tsr_rt/controller.hpp", "include/tsr_rt/tsr_model.h",
                "include/tsr_rt/tsr_model_layout.h", "lib/cmake/tsr_rt/tsr_rtConfig.cmake",
                "lib/cmake/tsr_rt/tsr_rt_find_eigen.cmake"):
        assert (install_prefix / rel).is_file() or (install_prefix / rel.replace("lib/", "lib64/")).is_file(), rel
    # Nothing at the include root but the tsr_rt/ directory: no bare tsr_model.h to collide with.
    assert sorted(p.name for p in (install_prefix / "include").iterdir()) == ["tsr_rt"]
    assert list(install_prefix.glob("lib*/libtsr_rt.a")), "static library not installed"


def test_c_consumer_without_eigen(install_prefix: Path, tmp_path: Path, paper: tsr_rt.Scenario) -> None:
    build = tmp_path / "flight_loop"
    configure_and_build(REPO / "examples" / "flight_loop", build, "-DCMAKE_BUILD_TYPE=Release",
                        "-DCMAKE_DISABLE_FIND_PACKAGE_Eigen3=TRUE", prefixes=(install_prefix,),
                        only_prefixes=True)
    res = run([build / "flight_loop", "200"], timeout=600)
    print(res.stdout)
    assert res.returncode == 0, res.stdout
    m = re.search(r"settling time: ([0-9.]+) s", res.stdout)
    assert m, res.stdout
    assert re.search(r"worst step time: [0-9.]+ us", res.stdout)
    t_c = float(m.group(1))
    t_py = tsr_rt.simulate(paper, duration=200.0).settling_time()
    print(f"settling: flight_loop {t_c:.1f} s, tsr-rt simulate {t_py:.1f} s")
    assert abs(t_c - t_py) <= 1.0


def test_cpp_consumer_matches_python(install_prefix: Path, tmp_path: Path, paper: tsr_rt.Scenario) -> None:
    build = tmp_path / "cpp_consumer"
    configure_and_build(REPO / "examples" / "cpp_consumer", build, "-DCMAKE_BUILD_TYPE=Release",
                        prefixes=(install_prefix,), only_prefixes=True)
    rng = np.random.default_rng(10)
    meas = [(rng.uniform(-0.5, 0.5, 3), rng.uniform(-0.3, 0.3, 3)) for _ in range(40)]
    text = "".join(" ".join(f"{v:.17g}" for v in (*s, *w)) + "\n" for s, w in meas)
    res = run([build / "cpp_consumer"], timeout=120, stdin=text)
    assert res.returncode == 0, res.stdout
    rows = [ln.split() for ln in res.stdout.splitlines()]
    assert len(rows) == len(meas), res.stdout
    ctrl = tsr_rt.Controller(paper)
    for (s, w), row in zip(meas, rows):
        u, info = ctrl.step(s, w)
        assert int(row[0]) == info.status
        np.testing.assert_array_equal(np.array([float(v) for v in row[1:]]), u)
