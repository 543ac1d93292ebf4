"""CMake helpers shared by the tests that build C/C++ (the ctest suites, the install tree, the
consumers, the fuzz harness). A missing tool is a failure with the install hint, never a skip.

cmake comes from the `test` extra (PyPI's cmake, next to this Python) or PATH; Eigen from the
`test` extra (cmeel-eigen, in this Python's site-packages, always on CMAKE_PREFIX_PATH here) or
the system; doctest from Debian's doctest-dev (the README's test command installs it)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
CPP_BUILD = REPO / "build" / "cpp-tests"
# clang's ASan + UBSan build of fuzz/CMakeLists.txt: the fuzz harness and the C++ suites share
# its instrumented library (TSR_RT_FUZZ_BUILD_DIR to build elsewhere).
SANITIZER_BUILD = Path(os.environ.get("TSR_RT_FUZZ_BUILD_DIR", REPO / "build" / "fuzz"))
CLANG_HINT = "apt-get install -y clang libclang-rt-14-dev"
CPP_FLAGS = ["-DCMAKE_BUILD_TYPE=Release", "-DTSR_RT_BUILD_TESTS=ON", "-DTSR_RT_WERROR=ON"]
INSTALL_HINT = (
    "install the C++ test dependencies: `apt-get install -y doctest-dev` and "
    "`pip install \".[test]\"` (cmake and cmeel-eigen); the README's test command does both"
)


def run(cmd: list, timeout: float, cwd: Path | None = None, env: dict | None = None,
        stdin: str | None = None) -> subprocess.CompletedProcess:
    """Run a command, stdout and stderr together, never raising on a non-zero exit."""
    return subprocess.run([str(c) for c in cmd], cwd=cwd, stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, text=True, timeout=timeout, check=False,
                          env=env, input=stdin)


def tail(text: str, n: int = 200) -> str:
    return "\n".join(text.splitlines()[-n:])


def cmake() -> str:
    """The cmake installed next to this Python (the `test` extra) first, then PATH."""
    sibling = Path(sys.executable).with_name("cmake")
    if sibling.is_file() and os.access(sibling, os.X_OK):
        return str(sibling)
    exe = shutil.which("cmake")
    if exe is None:
        pytest.fail(f"cmake not found on PATH: {INSTALL_HINT}", pytrace=False)
    return exe


def ctest() -> str:
    """The ctest next to this cmake first (same version), then PATH."""
    sibling = Path(cmake()).resolve().with_name("ctest")
    if sibling.is_file() and os.access(sibling, os.X_OK):
        return str(sibling)
    exe = shutil.which("ctest")
    if exe is None:
        pytest.fail(f"ctest not found: {INSTALL_HINT}", pytrace=False)
    return exe


def prefix_path(*extra: str | Path) -> str:
    """CMAKE_PREFIX_PATH: extra prefixes, python's site-packages (the cmeel-eigen wheel) and
    the environment's own."""
    parts = [str(e) for e in extra] + [sysconfig.get_paths()["purelib"]]
    parts += [p for p in os.environ.get("CMAKE_PREFIX_PATH", "").split(os.pathsep) if p]
    return ";".join(parts)


def jobs() -> str:
    return str(max(1, min(os.cpu_count() or 1, 8)))


def configure_and_build(src: Path, build: Path, *defs: str, prefixes: tuple = (),
                        only_prefixes: bool = False, target: str | None = None,
                        timeout: float = 1800, parallel: str | None = None) -> None:
    """cmake configure (retrying once on a stale cache) and build; fail with the log.
    CMAKE_PREFIX_PATH is `prefixes`, then prefix_path()'s defaults unless only_prefixes (a
    consumer that is given nothing but the install prefix)."""
    path = ";".join(str(p) for p in prefixes) if only_prefixes else prefix_path(*prefixes)
    cmd = [cmake(), "-S", src, "-B", build, *defs, "-DCMAKE_PREFIX_PATH=" + path]
    res = run(cmd, timeout=300)
    if res.returncode != 0 and (build / "CMakeCache.txt").exists():
        shutil.rmtree(build)
        res = run(cmd, timeout=300)
    if res.returncode != 0:
        hint = f"{INSTALL_HINT}\n\n" if "doctest" in res.stdout else ""
        pytest.fail(f"CMake configure of {src} failed: {hint}{tail(res.stdout)}", pytrace=False)
    build_cmd = [cmake(), "--build", build, "--parallel", parallel or jobs()]
    if target:
        build_cmd += ["--target", target]
    res = run(build_cmd, timeout=timeout)
    if res.returncode != 0:
        pytest.fail(f"build of {src} failed:\n{tail(res.stdout)}", pytrace=False)


def sanitizer_build(*targets: str) -> Path:
    """Configure SANITIZER_BUILD with clang and build `targets` there; returns the build
    directory (the library's tree, tests/cpp included, is its `tsr_rt` folder)."""
    clang, clangxx = shutil.which("clang"), shutil.which("clang++")
    if clang is None or clangxx is None:
        pytest.fail(f"clang not found: the sanitizer build needs clang with libFuzzer: `{CLANG_HINT}`", pytrace=False)
    cmd = [cmake(), "-S", REPO / "fuzz", "-B", SANITIZER_BUILD, f"-DCMAKE_C_COMPILER={clang}",
           f"-DCMAKE_CXX_COMPILER={clangxx}", "-DCMAKE_PREFIX_PATH=" + prefix_path()]
    res = run(cmd, timeout=600)
    if res.returncode != 0:
        pytest.fail(f"configuring fuzz/ failed (is libclang-rt-14-dev installed? `{CLANG_HINT}`; doctest-dev?):\n"
                    + tail(res.stdout, 80), pytrace=False)
    res = run([cmake(), "--build", SANITIZER_BUILD, "--parallel", jobs(), "--target", *targets], timeout=1800)
    if res.returncode != 0:
        hint = "" if "fuzzer" not in res.stdout else f" (libFuzzer runtime missing? `{CLANG_HINT}`)"
        pytest.fail(f"building {', '.join(targets)} in {SANITIZER_BUILD} failed{hint}:\n" + tail(res.stdout, 80),
                    pytrace=False)
    return SANITIZER_BUILD
