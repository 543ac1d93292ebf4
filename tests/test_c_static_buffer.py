"""A C program that runs the controller in a static buffer it owns, with no heap allocation
(tests/c/static_buffer.c), built against the installed package (conftest.install_prefix) with
nothing but CMAKE_PREFIX_PATH=<prefix> and Eigen made unfindable, like flight software would.

The program defines the malloc family itself (glibc), so every heap call in the process is
counted, libstdc++'s included. It asserts, and this test checks again from its output:
* zero heap calls across tsr_rt_params_init + tsr_rt_memsize + tsr_rt_create_in + a 400-sample
  closed loop + tsr_rt_destroy (and the rejected misaligned / too-small create_in calls);
* zero heap calls for a rejected parameter set (memsize and create_in of N = 0);
* that the hook does count: the same loop through tsr_rt_create makes exactly one malloc and one
  free.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from cmake_tools import REPO, configure_and_build, run


@pytest.fixture(scope="module")
def static_buffer(install_prefix: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    build = tmp_path_factory.mktemp("static_buffer")
    configure_and_build(REPO / "tests" / "c", build, "-DCMAKE_BUILD_TYPE=Release",
                        "-DCMAKE_DISABLE_FIND_PACKAGE_Eigen3=TRUE", prefixes=(install_prefix,),
                        only_prefixes=True)
    return build / "static_buffer"


def _calls(text: str, what: str) -> dict:
    m = re.search(re.escape(what) + r"[^:]*: (\d+) heap calls \(malloc (\d+), calloc (\d+), realloc (\d+), "
                  r"free (\d+), aligned (\d+)\)", text)
    assert m, text
    return dict(zip(("total", "malloc", "calloc", "realloc", "free", "aligned"), map(int, m.groups())))


@pytest.mark.parametrize("N", [2, 10])
def test_static_buffer_makes_no_heap_call(static_buffer: Path, N: int) -> None:
    res = run([static_buffer, str(N)], timeout=120)
    print(res.stdout)
    assert res.returncode == 0, res.stdout
    assert "static_buffer: all checks passed" in res.stdout
    assert _calls(res.stdout, "static buffer")["total"] == 0
    heap = _calls(res.stdout, "tsr_rt_create path")
    assert heap["malloc"] == 1 and heap["free"] == 1 and heap["total"] == 2  # the hook counts the library
    assert _calls(res.stdout, "rejected params")["total"] == 0
    m = re.search(r"\|x\| ([0-9.]+) -> ([0-9.]+), 0 not ok, 0 out of bounds", res.stdout)
    assert m and float(m.group(2)) < 0.5 * float(m.group(1)), res.stdout


def test_static_buffer_memsize_matches_python(static_buffer: Path) -> None:
    """The program's tsr_rt_memsize table against the binding's, for N = 1, 2, 10, 50."""
    from tsr_rt import _core, _testing

    res = run([static_buffer, "--memsize"], timeout=60)
    assert res.returncode == 0, res.stdout
    rows = re.findall(r"N=(\d+): (\d+) bytes \(with the TM speed limit rows: (\d+)\)", res.stdout)
    assert [int(r[0]) for r in rows] == [1, 2, 10, 50], res.stdout
    for N, plain, rows_ in rows:
        assert int(plain) == _testing.capi_memsize({"N": int(N), "dl_rate_max": float("inf")})
        assert int(rows_) == _testing.capi_memsize({"N": int(N), "dl_rate_max": 0.1}) > int(plain)
