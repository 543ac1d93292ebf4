"""Configure, build and run the C++ (doctest) suites under tests/cpp through ctest: once as
the Release build with warnings as errors, once under AddressSanitizer and
UndefinedBehaviorSanitizer, and the QP suite plus the short controller cases under valgrind
memcheck.

Build trees live in build/cpp-tests* (git-ignored; reused between runs, so only changed files
are rebuilt). Eigen is found through CMAKE_PREFIX_PATH = python's site-packages (the
cmeel-eigen wheel) or the system. A missing cmake, doctest or valgrind is a failure, not a skip.
"""

from __future__ import annotations

import shutil

import pytest

from cmake_tools import REPO, configure_and_build, ctest, prefix_path, run, tail

COMMON = ["-DCMAKE_BUILD_TYPE=Release", "-DTSR_RT_BUILD_TESTS=ON", "-DTSR_RT_WERROR=ON"]


def _ctest(build) -> None:
    res = run([ctest(), "--output-on-failure", "--timeout", "900"], timeout=2400, cwd=build)
    if res.returncode != 0:
        pytest.fail(f"ctest failed in {build}:\n{tail(res.stdout, 400)}", pytrace=False)
    print(tail(res.stdout, 20))


def test_cpp_suite() -> None:
    build = REPO / "build" / "cpp-tests"
    configure_and_build(REPO, build, *COMMON, "-DCMAKE_PREFIX_PATH=" + prefix_path())
    _ctest(build)


def test_cpp_suite_sanitized() -> None:
    """ASan + UBSan: any report aborts the test binary (halt_on_error via -fno-sanitize-recover)."""
    build = REPO / "build" / "cpp-tests-asan"
    flags = "-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer"
    configure_and_build(REPO, build, *COMMON, "-DCMAKE_PREFIX_PATH=" + prefix_path(),
                        f"-DCMAKE_CXX_FLAGS={flags}", f"-DCMAKE_C_FLAGS={flags}",
                        "-DCMAKE_EXE_LINKER_FLAGS=-fsanitize=address,undefined")
    _ctest(build)


def test_cpp_controller_under_valgrind() -> None:
    valgrind = shutil.which("valgrind")
    if valgrind is None:
        pytest.fail("valgrind not found: apt-get install valgrind", pytrace=False)
    build = REPO / "build" / "cpp-tests"
    configure_and_build(REPO, build, *COMMON, "-DCMAKE_PREFIX_PATH=" + prefix_path())
    # The QP suite whole, and the controller cases that are not long closed loops (valgrind
    # runs ~50x slower; the closed loops are covered by the sanitizer build).
    cases = ("--test-case=a bad measurement*,a bad first*,constructor*,"
             "status strings,error_state*")
    for exe, args in ((build / "tests" / "cpp" / "test_qp", []),
                      (build / "tests" / "cpp" / "test_controller", [cases])):
        res = run([valgrind, "--error-exitcode=99", "--leak-check=full",
                   "--errors-for-leak-kinds=definite", exe, *args], timeout=2400)
        assert res.returncode == 0, tail(res.stdout, 200)
        print(tail(res.stdout, 6))
