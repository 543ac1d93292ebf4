"""``python -m bench.ab --base REV``: the C++ step of this tree against another commit's, paired.

Both trees' ``tsr_rt_bench`` (bench/cpp/bench_step.cpp, the same closed loop on the paper
scenario) are built in Release, the base from a git worktree under build/ab/. With
``--model-dir DIR`` instead, the base is this tree with the generic model and "this" is this tree
built on the model in DIR (``python -m codegen --fixed``: the paper mission's is
cpp/generated/fixed_paper). Then, per
horizon, the two programs run in alternating blocks (base, this, base, this, ...), each block one
closed loop of ``--steps`` samples on its own plant, so that both see the same machine state and
its drift cancels. Printed per horizon: each side's median over its blocks of the block's step
median, and the median and p10-p90 of the per-pair ratio this / base (1.00: the same speed).
"""

from __future__ import annotations

import argparse
import subprocess
from pathlib import Path

from . import report
from .latency import parse_cpp_bench

AB_DIR = report.ROOT / "build" / "ab"


def _build(src: Path, build: Path, model_dir: Path | None = None) -> Path:
    """tsr_rt_bench of the tree at src, in build (on the model in model_dir, default the generic
    one); returns the program."""
    model = [f"-DTSR_RT_MODEL_DIR={model_dir.resolve()}"] if model_dir else []
    if not (build / "CMakeCache.txt").exists() or model:
        subprocess.run(["cmake", "-S", str(src), "-B", str(build), "-DTSR_RT_BUILD_BENCH=ON", "-DCMAKE_BUILD_TYPE=Release",
                        *model], check=True, capture_output=True, text=True)
    subprocess.run(["cmake", "--build", str(build), "-j2", "--target", "tsr_rt_bench"], check=True, capture_output=True,
                   text=True)
    return build / "tsr_rt_bench"


def _base_tree(rev: str) -> Path:
    """A worktree of rev under build/ab/ (made once, moved to rev)."""
    tree = AB_DIR / "base-src"
    if not tree.exists():
        subprocess.run(["git", "-C", str(report.ROOT), "worktree", "add", "--detach", str(tree), rev], check=True,
                       capture_output=True, text=True)
    subprocess.run(["git", "-C", str(tree), "checkout", "--detach", "-q", rev], check=True, capture_output=True, text=True)
    return tree


def _block(exe: Path, N: int, steps: int) -> float:
    """The step median [us] of one closed loop of `steps` samples."""
    out = subprocess.run([str(exe), str(N), str(steps), "1", "0"], check=True, capture_output=True, text=True).stdout
    return parse_cpp_bench(out)["step"]["median"]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m bench.ab", description=__doc__.splitlines()[0])
    which = ap.add_mutually_exclusive_group(required=True)
    which.add_argument("--base", help="the commit to compare with (any git revision)")
    which.add_argument("--model-dir", type=Path, help="compare this tree's generic model with the model in DIR")
    ap.add_argument("--horizons", default="2,5,10,20,50", help="N, comma-separated")
    ap.add_argument("--pairs", type=int, default=15, help="block pairs per horizon")
    ap.add_argument("--steps", type=int, default=1000, help="samples per block")
    a = ap.parse_args(argv)
    if a.model_dir:
        base = _build(report.ROOT, AB_DIR / "this")
        this = _build(report.ROOT, AB_DIR / "model", a.model_dir)
        title = f"this tree ({report.git_commit()}) on the model in {a.model_dir} against the generic model"
        cmd = f"--model-dir {a.model_dir}"
    else:
        base_rev = subprocess.run(["git", "-C", str(report.ROOT), "rev-parse", "--short", a.base], check=True,
                                  capture_output=True, text=True).stdout.strip()
        base = _build(_base_tree(a.base), AB_DIR / "base")
        this = _build(report.ROOT, AB_DIR / "this")
        title = f"this tree ({report.git_commit()}) against {base_rev}"
        cmd = f"--base {a.base}"
    m = report.machine()
    print(f"# A/B of the C++ step: {title}\n")
    print(report.machine_line(m))
    print(f"load average at start: {report.load_average()}\n")
    print(f"`python -m bench.ab {cmd} --horizons {a.horizons} --pairs {a.pairs} --steps {a.steps}`: "
          f"per N, {a.pairs} pairs of blocks of {a.steps} samples, alternating\n")
    print("| N | base step median [us] | this step median [us] | ratio this / base, median | p10-p90 |")
    print("|---|---|---|---|---|")
    for N in (int(v) for v in a.horizons.split(",") if v.strip()):
        pairs = [(_block(base, N, a.steps), _block(this, N, a.steps)) for _ in range(a.pairs)]
        r = report.ratio_stats([t / b for b, t in pairs])
        print(f"| {N} | {report.pct([b for b, _ in pairs], 50):.2f} | {report.pct([t for _, t in pairs], 50):.2f} | "
              f"{r['median']:.3f} | {r['p10']:.3f}-{r['p90']:.3f} |")
    print(f"\nload average at end: {report.load_average()}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
