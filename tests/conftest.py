"""Shared fixtures and the two test tiers.

* Default tier, ``python -m pytest``: every behaviour (model, QP against daqp, controller
  against IPOPT, closed loops, C API parity, the C++ suites in one Release build under ctest,
  the installed CMake package with a C and a C++ consumer, bad input, short property runs).
* Campaign tier, ``python -m pytest -m campaign``: the ASan+UBSan build of the C++ suites,
  valgrind, the libFuzzer campaign, long property runs and the N = 50 closed loops.
  ``TSR_RT_CAMPAIGN_SIZE`` (default 1) multiplies every campaign's size: random steps,
  hypothesis examples, fuzzing seconds, the C++ suites' long cases.

``pyproject.toml`` deselects the campaign marker by default; a later ``-m`` replaces it.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from tsr_rt import Scenario

from cmake_tools import CPP_BUILD, CPP_FLAGS, REPO, cmake, configure_and_build, run, tail
from tiers import campaign_size


def pytest_configure(config: pytest.Config) -> None:
    campaign_size()  # a bad knob is a usage error before anything runs


@pytest.fixture(scope="session")
def paper() -> Scenario:
    """The paper scenario (frozen dataclass with read-only arrays: safe to share)."""
    return Scenario.paper()


@pytest.fixture(scope="session")
def recommended() -> Scenario:
    return Scenario.recommended()


@pytest.fixture(scope="session")
def cpp_build() -> Path:
    """One Release build of the library and its C++ suites, shared by every test that needs
    the library built by CMake (ctest, valgrind, the install tree for the consumers); in
    build/cpp-tests, built once per session and reused between sessions."""
    configure_and_build(REPO, CPP_BUILD, *CPP_FLAGS)
    return CPP_BUILD


@pytest.fixture(scope="session")
def install_prefix(cpp_build: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """`cmake --install` of that build into a fresh prefix: the package a consumer finds."""
    prefix = tmp_path_factory.mktemp("install") / "prefix"
    res = run([cmake(), "--install", cpp_build, "--prefix", prefix], timeout=300)
    assert res.returncode == 0, tail(res.stdout)
    return prefix
