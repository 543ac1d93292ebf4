"""The C++ (doctest) suites under tests/cpp, run through ctest.

Default tier: the shared Release build (conftest.cpp_build, warnings as errors), short runs.
Campaign tier (`-m campaign`): the same build with the long cases (TSR_RT_CAMPAIGN_SIZE, N = 50
included), the suites (short runs) under AddressSanitizer + UndefinedBehaviorSanitizer (clang's
runtimes, in the fuzz harness's instrumented build; any report aborts the binary), and the QP
suite plus the short controller cases under valgrind memcheck. Build trees live in
build/cpp-tests and build/fuzz (git-ignored, reused between runs). A missing
cmake, doctest or valgrind is a failure, not a skip.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

from cmake_tools import ctest, jobs, run, sanitizer_build, tail
from tiers import campaign_size


def _ctest(build: Path, campaign: bool) -> None:
    env = {**os.environ, "TSR_RT_CAMPAIGN_SIZE": f"{campaign_size():g}" if campaign else "0"}
    # The suites side by side, one a core: each is a single thread.
    res = run([ctest(), "--output-on-failure", "--timeout", "1800", "--parallel", jobs()], timeout=3600, cwd=build,
              env=env)
    if res.returncode != 0:
        pytest.fail(f"ctest failed in {build}:\n{tail(res.stdout, 400)}", pytrace=False)
    print(tail(res.stdout, 20))


def test_cpp_suite(cpp_build: Path) -> None:
    _ctest(cpp_build, campaign=False)


@pytest.mark.campaign
def test_cpp_suite_long_cases(cpp_build: Path) -> None:
    _ctest(cpp_build, campaign=True)


@pytest.mark.campaign
def test_cpp_suite_sanitized() -> None:
    # clang's ASan + UBSan tree of the fuzz harness (one instrumented library for both; Eigen's
    # assertions on, no NDEBUG). The default tier's sizes: the sanitizers look for memory and
    # UB errors, which the short runs reach; the N = 50 loops under ASan would take ~10 minutes.
    build = sanitizer_build("tsr_rt_cpp_suites")
    _ctest(build / "tsr_rt", campaign=False)


@pytest.mark.campaign
def test_cpp_controller_under_valgrind(cpp_build: Path) -> None:
    valgrind = shutil.which("valgrind")
    if valgrind is None:
        pytest.fail("valgrind not found: apt-get install -y valgrind", pytrace=False)
    # The QP suite whole, and the controller cases that are not long closed loops (valgrind
    # runs ~50x slower; the closed loops are covered by the sanitizer build).
    cases = ("--test-case=a bad measurement*,a bad first*,constructor*,"
             "status strings,error_state*")
    env = {**os.environ, "TSR_RT_CAMPAIGN_SIZE": "0"}
    for exe, args in ((cpp_build / "tests" / "cpp" / "test_qp", []),
                      (cpp_build / "tests" / "cpp" / "test_controller", [cases])):
        res = run([valgrind, "--error-exitcode=99", "--leak-check=full",
                   "--errors-for-leak-kinds=definite", exe, *args], timeout=2400, env=env)
        assert res.returncode == 0, tail(res.stdout, 200)
        print(tail(res.stdout, 6))
