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

import os
import threading
from pathlib import Path

import pytest

from tsr_rt import Scenario

from cmake_tools import CPP_BUILD, CPP_FLAGS, REPO, cmake, configure_and_build, run, tail
from tiers import campaign_size


def pytest_configure(config: pytest.Config) -> None:
    campaign_size()  # a bad knob is a usage error before anything runs
    try:
        import tsr_rt._testing  # noqa: F401
    except ImportError as e:
        raise pytest.UsageError(
            f"tsr_rt._testing is missing ({e}): the tests need the test build, "
            "pip install \".[test]\" -Ccmake.define.TSR_RT_PYTHON_TESTING=ON (the README's test command)") from None


@pytest.fixture(scope="session")
def paper() -> Scenario:
    """The paper scenario (frozen dataclass with read-only arrays: safe to share)."""
    return Scenario.paper()


@pytest.fixture(scope="session")
def recommended() -> Scenario:
    return Scenario.recommended()


class _CppBuild:
    """The CMake build behind cpp_build, on a thread of its own from the end of collection: it
    compiles on the second core while the Python tests (one core) run, and the modules that
    need it run last (pytest_collection_modifyitems)."""

    def __init__(self) -> None:
        self._thread: threading.Thread | None = None
        self._error: BaseException | None = None

    def start(self) -> None:
        if self._thread is None:
            self._thread = threading.Thread(target=self._build, name="cpp_build", daemon=True)
            self._thread.start()

    def _build(self) -> None:
        try:
            # One core fewer than the machine has: the other runs the Python tests meanwhile.
            configure_and_build(REPO, CPP_BUILD, *CPP_FLAGS, parallel=str(max(1, (os.cpu_count() or 2) - 1)))
        except BaseException as e:  # pytest.fail's outcome too: raised again in the fixture
            self._error = e

    def wait(self) -> Path:
        self.start()
        assert self._thread is not None
        self._thread.join()
        if self._error is not None:
            raise self._error
        return CPP_BUILD


_CPP_BUILD = _CppBuild()


def _needs_cpp_build(item: pytest.Item) -> bool:
    return "cpp_build" in getattr(item, "fixturenames", ())


@pytest.hookimpl(trylast=True)
def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Whole modules that use cpp_build move to the end, in their order (a module's items stay
    together, so its module-scoped fixtures are built once)."""
    late = {item.nodeid.split("::")[0] for item in items if _needs_cpp_build(item)}
    items[:] = ([i for i in items if i.nodeid.split("::")[0] not in late]
                + [i for i in items if i.nodeid.split("::")[0] in late])


def pytest_collection_finish(session: pytest.Session) -> None:
    if not session.config.option.collectonly and any(_needs_cpp_build(i) for i in session.items):
        _CPP_BUILD.start()


@pytest.fixture(scope="session")
def cpp_build() -> Path:
    """One Release build of the library and its C++ suites, shared by every test that needs
    the library built by CMake (ctest, valgrind, the install tree for the consumers); in
    build/cpp-tests, built once per session (in the background, see _CppBuild) and reused
    between sessions."""
    return _CPP_BUILD.wait()


@pytest.fixture(scope="session")
def install_prefix(cpp_build: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """`cmake --install` of that build into a fresh prefix: the package a consumer finds."""
    prefix = tmp_path_factory.mktemp("install") / "prefix"
    res = run([cmake(), "--install", cpp_build, "--prefix", prefix], timeout=300)
    assert res.returncode == 0, tail(res.stdout)
    return prefix
