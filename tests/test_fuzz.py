"""Build the libFuzzer harness over the C API (fuzz/) with clang, replay its regression inputs
and run a bounded fuzz campaign; any finding fails the test (issue 6, item 2).

* The harness is fuzz/fuzz_c_api.c, built by fuzz/CMakeLists.txt (which builds the library
  from the top CMakeLists) with -fsanitize=fuzzer,address,undefined, in build/fuzz
  (git-ignored, reused between runs; TSR_RT_FUZZ_BUILD_DIR to build elsewhere).
* Its start-up runs the fixed C API contract checks (NULL pointers -> INVALID_ARGUMENT,
  tsr_rt_create's message buffer, non-finite reset/set_tension arguments, status strings).
* fuzz/regressions/: inputs that once crashed the harness, replayed every run. A name starting
  with "open-" (or "strict-open-") is a finding not fixed yet: expected to crash (strict
  xfail; rename the file without "open-" when the fix lands). "strict-" inputs are replayed
  with TSR_RT_FUZZ_STRICT=1 (stricter checks, see the harness header).
* The campaign runs 90 x TSR_RT_CAMPAIGN_SIZE seconds (TSR_RT_FUZZ_SECONDS overrides) from
  deterministic seeds.
  A crash writes build/fuzz/artifacts/crash-*; the failure message says how to replay it and
  where to commit it.

clang is required; without it the test fails with the Debian packages to install.
Campaign tier: the whole module runs under `python -m pytest -m campaign`.
"""

from __future__ import annotations

import os
import random
import shutil
import subprocess
import time
from pathlib import Path

import pytest

from cmake_tools import SANITIZER_BUILD as BUILD
from cmake_tools import sanitizer_build
from tiers import sized

pytestmark = pytest.mark.campaign

REPO = Path(__file__).resolve().parents[1]
FUZZ = REPO / "fuzz"
REGRESSIONS = FUZZ / "regressions"
SECONDS = int(os.environ.get("TSR_RT_FUZZ_SECONDS", "0")) or sized(90)

OPEN_REASONS: dict[str, str] = {}  # file name -> why it is still expected to crash


def _run(cmd, timeout: float, env: dict | None = None, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                          timeout=timeout, check=False, env={**os.environ, **(env or {})})


def _tail(text: str, n: int = 80) -> str:
    return "\n".join(text.splitlines()[-n:])


@pytest.fixture(scope="module")
def fuzzer() -> Path:
    t0 = time.perf_counter()
    exe = sanitizer_build("tsr_rt_fuzz") / "tsr_rt_fuzz"
    assert exe.is_file(), exe
    print(f"\nfuzz harness built in {time.perf_counter() - t0:.1f} s: {exe}")
    return exe


def _seed_corpus(directory: Path) -> None:
    """Deterministic seeds: random byte strings long enough to reach many calls per input
    (the parameter draw takes ~70 bytes), plus the fixed regression inputs."""
    directory.mkdir(parents=True, exist_ok=True)
    rnd = random.Random(6)
    for i in range(16):
        n = rnd.choice([256, 512, 1024, 2048])
        (directory / f"seed{i:02d}").write_bytes(bytes(rnd.randrange(256) for _ in range(n)))
    for f in REGRESSIONS.glob("*.bin"):
        if "open-" not in f.name and not f.name.startswith("strict-"):
            shutil.copy(f, directory / f.name)


def test_c_api_contract_checks_at_startup(fuzzer: Path, tmp_path: Path) -> None:
    """The harness's LLVMFuzzerInitialize: NULL pointers, create messages, rejected calls
    leave the controller unchanged, status strings (runs before any input)."""
    seed = tmp_path / "empty"
    seed.write_bytes(b"")
    r = _run([str(fuzzer), str(seed)], 120)
    assert r.returncode == 0, _tail(r.stdout)


def test_status_string_of_any_int(fuzzer: Path, tmp_path: Path) -> None:
    seed = tmp_path / "empty"
    seed.write_bytes(b"")
    r = _run([str(fuzzer), str(seed)], 120, env={"TSR_RT_FUZZ_STATUS_RANGE": "1"})
    assert r.returncode == 0, _tail(r.stdout)


def _regressions() -> list:
    out = []
    for f in sorted(REGRESSIONS.glob("*.bin")):
        marks = []
        if "open-" in f.name:
            marks = [pytest.mark.xfail(strict=True, reason=OPEN_REASONS.get(f.name, "open finding"))]
        out.append(pytest.param(f, id=f.name, marks=marks))
    return out


@pytest.mark.parametrize("path", _regressions())
def test_regression_input(fuzzer: Path, path: Path) -> None:
    env = {"TSR_RT_FUZZ_STRICT": "1"} if path.name.startswith("strict-") else {}
    r = _run([str(fuzzer), "-rss_limit_mb=4096", str(path)], 300, env=env)
    assert r.returncode == 0, f"{path.name}:\n" + _tail(r.stdout)


def test_fuzz_campaign(fuzzer: Path) -> None:
    work = BUILD / "campaign"
    if work.exists():
        shutil.rmtree(work)
    corpus, artifacts = work / "corpus", work / "artifacts"
    _seed_corpus(corpus)
    artifacts.mkdir(parents=True)
    cmd = [str(fuzzer), f"-max_total_time={SECONDS}", "-max_len=2048", "-timeout=60",
           "-rss_limit_mb=4096", "-seed=1", "-print_final_stats=1", f"-artifact_prefix={artifacts}/",
           str(corpus)]
    t0 = time.perf_counter()
    r = _run(cmd, SECONDS + 600)
    found = sorted(p for p in artifacts.iterdir() if p.name.split("-")[0] in ("crash", "leak", "timeout", "oom"))
    stats = [ln for ln in r.stdout.splitlines() if ln.startswith(("stat::", "Done "))]
    print(f"\nfuzz campaign: {time.perf_counter() - t0:.0f} s, " + "; ".join(stats))
    if r.returncode != 0 or found:
        how = "\n".join(
            f"  {p}\n    replay: TSR_RT_FUZZ_VERBOSE=1 {fuzzer} {p}\n"
            f"    then commit it as fuzz/regressions/open-<what>.bin (see fuzz/README.md)" for p in found)
        pytest.fail(f"the fuzz campaign found {len(found) or 'a'} problem(s) (exit {r.returncode}):\n{how}\n"
                    + _tail(r.stdout, 60), pytrace=False)
