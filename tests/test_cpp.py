"""Configure, build and run the C++ (doctest) test suite under tests/cpp through ctest.

The build is Release with -DTSR_RT_BUILD_TESTS=ON -DTSR_RT_WERROR=ON in build/cpp-tests
(git-ignored; reused between runs, so only changed files are rebuilt). Set TSR_RT_CPP_BUILD_DIR
to build elsewhere. Eigen is found through CMAKE_PREFIX_PATH = python's site-packages (the
cmeel-eigen wheel) or the system. A missing cmake or doctest is a failure, not a skip.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sysconfig
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
INSTALL_HINT = (
    "install the C++ test dependencies: `apt-get install cmake doctest-dev` "
    "(doctest-dev provides doctestConfig.cmake; the README's test command installs it)"
)


def _run(cmd: list[str], timeout: float, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                          text=True, timeout=timeout, check=False)


def _tail(text: str, n: int = 200) -> str:
    lines = text.splitlines()
    return "\n".join(lines[-n:])


def _find_ctest(cmake: str) -> str | None:
    # The ctest that comes with this cmake first (same version), then PATH.
    real = Path(cmake).resolve()
    sibling = real.with_name("ctest")
    if sibling.is_file() and os.access(sibling, os.X_OK):
        return str(sibling)
    return shutil.which("ctest")


def test_cpp_suite() -> None:
    cmake = shutil.which("cmake")
    if cmake is None:
        pytest.fail(f"cmake not found on PATH: {INSTALL_HINT}", pytrace=False)
    ctest = _find_ctest(cmake)
    if ctest is None:
        pytest.fail(f"ctest not found next to {cmake} or on PATH: {INSTALL_HINT}", pytrace=False)

    build = Path(os.environ.get("TSR_RT_CPP_BUILD_DIR", REPO / "build" / "cpp-tests"))
    prefix = [sysconfig.get_paths()["purelib"]]
    prefix += [p for p in os.environ.get("CMAKE_PREFIX_PATH", "").split(os.pathsep) if p]
    configure = [
        cmake, "-S", str(REPO), "-B", str(build),
        "-DCMAKE_BUILD_TYPE=Release",
        "-DTSR_RT_BUILD_TESTS=ON",
        "-DTSR_RT_WERROR=ON",
        "-DCMAKE_PREFIX_PATH=" + ";".join(prefix),
    ]
    res = _run(configure, timeout=300)
    if res.returncode != 0 and (build / "CMakeCache.txt").exists():
        # A stale cache (another cmake, generator or source dir): start the build dir afresh.
        shutil.rmtree(build)
        res = _run(configure, timeout=300)
    if res.returncode != 0:
        if "doctest" in res.stdout:
            pytest.fail(f"CMake could not find doctest: {INSTALL_HINT}\n\n{_tail(res.stdout)}",
                        pytrace=False)
        pytest.fail(f"CMake configure failed:\n{_tail(res.stdout)}", pytrace=False)

    jobs = str(max(1, min(os.cpu_count() or 1, 8)))
    res = _run([cmake, "--build", str(build), "--parallel", jobs], timeout=1800)
    if res.returncode != 0:
        pytest.fail(f"C++ test build failed:\n{_tail(res.stdout)}", pytrace=False)

    res = _run([ctest, "--output-on-failure", "--timeout", "600"], timeout=1800, cwd=build)
    if res.returncode != 0:
        pytest.fail(f"ctest failed:\n{_tail(res.stdout, 400)}", pytrace=False)
