"""The flight targets (docs/flight-targets.md), campaign tier: on each of the four targets of
cmake/toolchains/, built as docs/flight-targets.md says from this tree, the processor-in-the-loop
programs (targets/pil) of the paper scenario, the recommended preset and the paper at N = 10
and 50 run under qemu, and

* the linked image references no heap, exception or RTTI symbol (nm), and no call path from
  tsr_rt_create_in, tsr_rt_feedback or tsr_rt_prepare reaches one (its disassembly);
* the controls equal the x86-64 host build's to 1e-9 of each control's range over the run,
  with the same statuses, and the settling time and final dl equal the host's to the printed
  digits (0.1 s, 0.1 mm);
* the instruction counts are the same on two runs, and the stack bound of each root exists
  (no recursion, no dynamic frame; the one indirect call is the clock hook) and covers the
  stack the bare-metal runs painted.

The campaign command installs the cross compilers and qemu (targets.toolchain.APT_PACKAGES);
a missing one is a failure with that hint, never a skip."""

from __future__ import annotations

import concurrent.futures
import os
from pathlib import Path

import numpy as np
import pytest

from targets import build, counts, image, stack
from targets.scenarios import TRANSIENT_S, WINDOW_S, pil_scenarios
from targets.toolchain import APT_PACKAGES, HOST, REPO, TARGETS, missing_tools

pytestmark = pytest.mark.campaign

ROOTS = list(stack.ROOTS)
# The functions that call the clock hook, the one indirect call: clock_now, and seconds_since
# where the compiler inlines clock_now into it.
CLOCK_HOOK = {"_ZN6tsr_rt9clock_nowEv", "_ZN6tsr_rt13seconds_sinceEd"}


def _on_every_core(fn, items) -> list:
    """fn over items, one emulator per core at a time: each run is a single-threaded qemu (the
    soft-float Cortex-M4F's recommended transient alone takes minutes)."""
    with concurrent.futures.ThreadPoolExecutor(os.cpu_count() or 1) as pool:
        return list(pool.map(fn, items))


def _built(target, tmp_path_factory) -> dict[str, Path]:
    missing = missing_tools(target)
    if missing:
        pytest.fail(f"{', '.join(missing)} not found: apt-get install -y {' '.join(APT_PACKAGES)}", pytrace=False)
    work = tmp_path_factory.mktemp(target.name)
    try:
        prefix = build.install_library(target, work, "-DTSR_RT_BUILD_SIM=OFF")
        return build.build_programs(target, prefix, work, pil_scenarios())
    except build.BuildError as e:
        pytest.fail(str(e), pytrace=False)


@pytest.fixture(scope="module")
def host_runs(install_prefix, tmp_path_factory) -> dict[str, build.PilRun]:
    # The reference library is the hosted Release build the C++ suites use (conftest.cpp_build,
    # installed): the same sources and flags that a hosted install_library would compile again.
    try:
        exes = build.build_programs(HOST, install_prefix, tmp_path_factory.mktemp(HOST.name), pil_scenarios())
    except build.BuildError as e:
        pytest.fail(str(e), pytrace=False)
    return dict(zip(exes, _on_every_core(lambda exe: build.parse(build.run(HOST, exe)), exes.values())))


@pytest.fixture(scope="module", params=sorted(TARGETS))
def target_exes(request, tmp_path_factory):
    target = TARGETS[request.param]
    return target, _built(target, tmp_path_factory)


@pytest.fixture(scope="module")
def plugin(tmp_path_factory) -> Path:
    return counts.build_plugin(tmp_path_factory.mktemp("plugin"))


def test_image_has_no_heap_exceptions_or_rtti(target_exes) -> None:
    target, exes = target_exes
    for name, exe in exes.items():
        assert image.forbidden_symbols(target, exe) == [], (target.name, name)
        funcs = stack.parse_disassembly(stack.disassemble(target.tool("objdump"), exe), stack.arch_of(target.triple))
        for root in ROOTS + ["tsr_rt_step"]:
            assert root in funcs, (target.name, name, root)
        assert image.reachable_forbidden(funcs, ROOTS + ["tsr_rt_step"]) == [], (target.name, name)


def test_pil_matches_the_host(target_exes, host_runs) -> None:
    target, exes = target_exes
    scenarios = pil_scenarios()
    runs = _on_every_core(lambda name: build.parse(build.run(target, exes[name])), scenarios)
    for (name, (scenario, samples)), got in zip(scenarios.items(), runs):
        ref = host_runs[name]
        assert len(got.status) == samples
        np.testing.assert_array_equal(got.status, ref.status, err_msg=f"{target.name} {name}")
        scale = np.maximum(np.abs(ref.u).max(axis=0), 1e-12)
        worst = float((np.abs(got.u - ref.u) / scale).max())
        print(f"{target.name} {name}: max |u - u_host| / range = {worst:.3g}")
        assert worst <= 1e-9, (target.name, name, worst)
        if WINDOW_S[name] == TRANSIENT_S:
            ts, dl = build.settling_and_final_dl(got, scenario.dT)
            ts_ref, dl_ref = build.settling_and_final_dl(ref, scenario.dT)
            print(f"{target.name} {name}: settles at {ts:.1f} s, final dl {dl:.4f} m (host {ts_ref:.1f} s, {dl_ref:.4f} m)")
            assert np.isfinite(ts_ref), name
            assert f"{ts:.1f} {dl:.4f}" == f"{ts_ref:.1f} {dl_ref:.4f}", (target.name, name)


def test_counts_repeat_and_the_stack_bound_holds(target_exes, plugin, tmp_path) -> None:
    target, exes = target_exes
    exe = exes["paper_short"]
    a, b = _on_every_core(lambda log: counts.count(target, exe, plugin, log), [tmp_path / "a.log", tmp_path / "b.log"])
    np.testing.assert_array_equal(a.step, b.step)
    np.testing.assert_array_equal(a.feedback, b.feedback)
    assert (a.feedback > 0).all() and (a.prepare > 0).all()
    funcs = stack.parse_disassembly(stack.disassemble(target.tool("objdump"), exe), stack.arch_of(target.triple))
    bounds = {root: stack.bound(funcs, root) for root in ROOTS}
    for root, bnd in bounds.items():
        assert bnd.recursion == [] and bnd.dynamic == [], (target.name, root, bnd)
        assert set(bnd.indirect) <= CLOCK_HOOK, (target.name, root, bnd.indirect)
        assert bnd.bytes is not None and bnd.bytes > 0
    if not target.linux:
        # The painted stack holds the reset handler's and main's frames and the deepest call.
        whole = stack.bound(funcs, "tsr_board_reset")
        assert whole.bytes is not None and 0 < a.pil.stack <= whole.bytes, (a.pil.stack, whole.bytes)


def test_freestanding_host_build_passes_its_suite(tmp_path) -> None:
    """The library with -fno-exceptions -fno-rtti on the host (TSR_RT_FREESTANDING=ON), and its
    C++ suite of the non-throwing API (tests/cpp/test_freestanding.cpp) under ctest."""
    from cmake_tools import configure_and_build, ctest, run, tail

    build_dir = tmp_path / "freestanding"
    configure_and_build(REPO, build_dir, "-DCMAKE_BUILD_TYPE=Release", "-DTSR_RT_BUILD_TESTS=ON",
                        "-DTSR_RT_WERROR=ON", "-DTSR_RT_FREESTANDING=ON")
    res = run([ctest(), "--output-on-failure"], timeout=600, cwd=build_dir)
    print(tail(res.stdout, 20))
    assert res.returncode == 0, tail(res.stdout)
    assert "test_freestanding" in res.stdout


@pytest.fixture(scope="module")
def m4f_float(tmp_path_factory):
    """The float build (TSR_RT_REAL=float) on the Cortex-M4F, whose FPU is single precision:
    its library and the PIL programs of the two transients."""
    target = TARGETS["cortex-m4f"]
    missing = missing_tools(target)
    if missing:
        pytest.fail(f"{', '.join(missing)} not found: apt-get install -y {' '.join(APT_PACKAGES)}", pytrace=False)
    work = tmp_path_factory.mktemp("cortex-m4f-float")
    scen = {k: v for k, v in pil_scenarios().items() if WINDOW_S[k] == TRANSIENT_S}
    try:
        prefix = build.install_library(target, work, "-DTSR_RT_BUILD_SIM=OFF", "-DTSR_RT_REAL=float")
        return target, prefix, build.build_programs(target, prefix, work, scen), scen
    except build.BuildError as e:
        pytest.fail(str(e), pytrace=False)


def test_float_build_keeps_no_soft_double_arithmetic_on_the_cortex_m4f(m4f_float) -> None:
    # What is left is the step timing's difference of two clock readings (clock.cpp,
    # seconds_since: a time from a fixed origin needs double), besides the conversions at the
    # double API. The double build references 15 kinds from every object of the library.
    target, prefix, _, _ = m4f_float
    assert image.soft_double_calls(target, prefix / "lib" / "libtsr_rt.a") == {"clock.cpp.obj": ["__aeabi_dsub"]}


def test_float_build_on_the_cortex_m4f_keeps_the_double_hosts_run(m4f_float, host_runs) -> None:
    # The float controller against the PIL's double plant on the target, the reference the
    # double host build: status 0 throughout, settling within 1 %, final dl within 1e-4 m.
    target, _, exes, scen = m4f_float
    runs = _on_every_core(lambda name: build.parse(build.run(target, exes[name])), list(scen))
    for (name, (scenario, samples)), got in zip(scen.items(), runs):
        ref = host_runs[name]
        assert len(got.status) == samples and (got.status == 0).all(), (name, np.unique(got.status))
        ts, dl = build.settling_and_final_dl(got, scenario.dT)
        ts_ref, dl_ref = build.settling_and_final_dl(ref, scenario.dT)
        print(f"cortex-m4f float {name}: settles at {ts:.1f} s, final dl {dl:.6f} m "
              f"(double host {ts_ref:.1f} s, {dl_ref:.6f} m)")
        assert abs(ts - ts_ref) <= 0.01 * ts_ref and abs(dl - dl_ref) <= 1e-4, (name, ts, ts_ref, dl, dl_ref)
