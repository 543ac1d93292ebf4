"""Documentation (issue 15, item 5; issue 25, item 8): the API reference builds without warnings,
the Python examples run, the README stands on its own (it points to nothing outside the
repository), its facts match the code, no doc or source comment names a path that is not in the
tree, and the bench's --record writes a dated results file."""

from __future__ import annotations

import ast
import io
import re
import subprocess
import sys
import tokenize
from pathlib import Path

import pytest

import tsr_rt
from tsr_rt import _core, _testing

from cmake_tools import REPO


def test_api_reference_builds_without_warnings(tmp_path) -> None:
    res = subprocess.run([sys.executable, "-W", "error", "-m", "pdoc", "-o", str(tmp_path), "tsr_rt"],
                         capture_output=True, text=True, cwd=tmp_path, timeout=600)
    assert res.returncode == 0, res.stderr
    assert "Warn" not in res.stderr and "warn" not in res.stdout.lower(), res.stderr
    page = (tmp_path / "tsr_rt" / "scenario.html").read_text()
    assert "kg m^2" in page and "predicted_states" in (tmp_path / "tsr_rt" / "controller.html").read_text()
    assert "tsr_rt" in (REPO / "README.md").read_text().split("## API reference")[1].split("##")[0]


def test_every_scenario_field_has_a_unit() -> None:
    doc = tsr_rt.Scenario.__doc__
    for p in tsr_rt.schema.PARAMS:
        line = next(ln for ln in doc.splitlines() if ln.strip().startswith(f"{p.name}:"))
        assert re.search(r"\[[^\]]+\]$", line.strip()), line
    for name, unit in (("sigma0", "MRP"), ("omega0", "rad/s")):
        assert unit in doc.split(f"{name}:")[1].split("\n    ")[0], name


@pytest.mark.parametrize("script, args, expect", [
    ("own_control_loop.py", ["--duration", "130"], r"settled \(\|x\| < 1e-2 for good\) at 125\.7 s"),
    ("model_mismatch.py", ["--duration", "20"], r"inertia \+20 %"),
    ("montecarlo_dask.py", ["--cases", "2", "--duration", "3", "--workers", "1"], r"success rate"),
])
def test_python_examples_run(script, args, expect, tmp_path) -> None:
    if script == "montecarlo_dask.py":
        pytest.importorskip("distributed", reason="the dask extra (pip install '.[dask]')")
    res = subprocess.run([sys.executable, str(REPO / "examples" / "python" / script), *args],
                         capture_output=True, text=True, cwd=tmp_path, timeout=600)
    assert res.returncode == 0, res.stderr
    assert re.search(expect, res.stdout), res.stdout


def test_readme_stands_alone_and_matches_the_code() -> None:
    readme = (REPO / "README.md").read_text()
    guides = {p.name: p.read_text() for p in (REPO / "docs").glob("*.md")}
    others = {name: (REPO / name).read_text() for name in ("bench/README.md", "CHANGELOG.md")}
    for name, text in {"README.md": readme, **guides, **others}.items():
        assert "../shared" not in text and "NOTES.md" not in text, name
        # Bad rates return the invalid-measurement status; only non-finite input raises.
        assert not re.search(r"rad/s\s+raises", text), name
    assert (REPO / "docs" / "paper.md").is_file() and "docs/paper.md" in readme
    # Every guide is linked from the README, and every docs/ link there exists.
    for name in guides:
        assert f"docs/{name}" in readme, name
    for link in re.findall(r"\(docs/([\w.-]+\.md)\)", readme):
        assert link in guides, link
    c = tsr_rt.Controller(tsr_rt.Scenario.paper())
    _, info = c.step([0, 0, 0], [0, 11.0, 0])
    assert info.status == 4
    # The memory table of docs/validation.md is tsr_rt_memsize on this code.
    rows = re.findall(r"^\| (\d+)(?: \(paper\))? \| (dense|stagewise) \| (\d+) \| (\d+) \| (\d+) \|$",
                      guides["validation.md"], re.M)
    assert len(rows) == 5, rows
    for n, _, plain, rate, dense in rows:
        assert _testing.capi_memsize({"N": int(n)}) == int(plain)
        assert _testing.capi_memsize({"N": int(n), "dl_rate_max": 0.1}) == int(rate)
        assert _testing.capi_memsize({"N": int(n), "qp_path": 1}) == int(dense)
    # The C header's call sequence calls tsr_rt_create with its four arguments.
    header = (REPO / "cpp" / "include" / "tsr_rt" / "tsr_rt.h").read_text()
    for call in re.findall(r"tsr_rt_create\(([^;]*)\);", header.split("#ifndef")[0]):
        assert call.count(",") == 3, call


def test_ci_runs_the_readmes_test_commands_and_they_install_the_targets_tools() -> None:
    """.ci/run runs the README's two test commands verbatim, and the campaign command installs
    every Debian package the flight targets need (targets.toolchain.APT_PACKAGES)."""
    from targets.toolchain import APT_PACKAGES

    readme = (REPO / "README.md").read_text()
    ci = (REPO / ".ci" / "run").read_text()
    commands = [ln.strip() for ln in readme.splitlines() if ln.startswith("    apt-get ")]
    campaign = [c for c in commands if "-m campaign" in c]
    assert len(campaign) == 1, commands
    # The default tier's install is the test build (tsr_rt._testing; conftest refuses without it).
    assert any("pip install \".[test]\" -Ccmake.define.TSR_RT_PYTHON_TESTING=ON && python -m pytest" in c
               for c in commands), commands
    for c in commands[:2]:
        assert c in ci, c
    assert campaign[0] in ci
    missing = [p for p in APT_PACKAGES if f" {p} " not in campaign[0]]
    assert missing == [], missing


# ---------------------------------------------------------------------------------------------
# No dangling path (issue 25, item 8): every file path named in a doc, or in a comment or
# docstring of the sources, is in the tree.

# Where a comment is read: the folders of the sources, and the kinds of file they hold.
_SOURCE_DIRS = ("cpp/", "python/", "tests/", "bench/", "codegen/", "fuzz/", "examples/", "targets/")
_SOURCE_KINDS = (".py", ".c", ".h", ".cpp", ".hpp", ".cc")
# A path-looking token: names joined by "/". Not after a name character, "/", "~", "$", ":",
# "." or "@", so that absolute paths (/tmp/x), URLs (https://host/x), ~/x, $VAR/x and host:x are
# not read as paths of the tree. Glob and placeholder characters are taken into the token, so
# that `cmake/toolchains/*.cmake` is one token (and skipped), not a dangling `cmake/toolchains/`.
_TOKEN = re.compile(r"(?<![\w/~$:.@%-])([\w.*?{}<>+-]+(?:/[\w.*?{}<>+-]*)+)")
# A pattern or a placeholder, not a path: glob characters, <what>, or a word in capitals that
# stands for a value (all-YYYY-MM-DD.md, presets/NAME.toml, DIR/x).
_PATTERN = re.compile(r"[*?{}<>]|(?<![A-Za-z])(?:YYYY|MM|DD|NAME|DIR|MODE|PRESET)(?![A-Za-z])")
# A markdown link's target, which resolves from the folder of the file that holds it.
_LINK = re.compile(r"\]\(([^)\s]+)\)")
_C_LEXEMES = re.compile(r'//[^\n]*|/\*.*?\*/|"(?:\\.|[^"\\\n])*"|\'(?:\\.|[^\'\\\n])*\'', re.S)

# (file, token) pairs that may name a path that is not in the tree, each with its reason. An
# entry no longer needed fails the test, so this list only shrinks.
_ALLOWED = {
    ("CHANGELOG.md", "tests/data/adaptive_off_reference.npz"): "the history names the file that a change removed",
}


def _tree() -> tuple[set[str], set[str]]:
    """The files git tracks, and those it would (untracked, not ignored: a file being written
    counts before its commit), as they are on disk; and every folder that holds one. Ignored
    output (build/, out/) is not in the tree, so no doc can point into it as if it were."""
    listed = subprocess.run(["git", "-C", str(REPO), "ls-files", "-co", "--exclude-standard"],
                            capture_output=True, text=True, check=True).stdout.splitlines()
    files = {f for f in listed if f and (REPO / f).is_file()}
    dirs = {p.as_posix() for f in files for p in Path(f).parents if p != Path(".")}
    return files, dirs


def _resolve(folder: Path, path: str) -> str | None:
    """folder/path with . and .. taken out; None if it leaves the repository."""
    parts: list[str] = []
    for part in (*folder.parts, *path.strip("/").split("/")):
        if part == "..":
            if not parts:
                return None
            parts.pop()
        elif part not in (".", ""):
            parts.append(part)
    return "/".join(parts)


def _pieces(rel: str, text: str) -> list[tuple[int, str]]:
    """(first line, text) of what is read: a doc whole; a source's comments and docstrings."""
    if rel.endswith(".md"):
        return [(1, text)]
    if rel.endswith(".py"):
        out = [(tok.start[0], tok.string) for tok in tokenize.generate_tokens(io.StringIO(text).readline)
               if tok.type == tokenize.COMMENT]
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
                doc = node.body[0] if node.body else None
                if isinstance(doc, ast.Expr) and isinstance(doc.value, ast.Constant) and isinstance(doc.value.value, str):
                    out.append((doc.lineno, doc.value.value))
        return sorted(out)
    # C and C++: the comments, with string and character literals stepped over.
    return [(text.count("\n", 0, m.start()) + 1, m.group(0)) for m in _C_LEXEMES.finditer(text)
            if m.group(0).startswith("/")]


def dangling_paths(rel: str, text: str, files: set[str], dirs: set[str]) -> list[tuple[int, str]]:
    """(line, path) of every path that text, the content of file rel, names and the tree lacks.

    A token is a path of the tree when its first name is a top-level entry (`docs/paper.md`) or an
    entry of rel's own folder (`results/targets.md` in bench/README.md, `sim/plant.py` in a module of
    python/tsr_rt); it must then exist from the root or from rel's folder. Any other token
    (`rad/s`, `tsr_rt/tsr_rt.h` as included, `resources/start_values.txt` inside the FMU archive)
    is not a claim about the tree. A markdown link must exist from rel's folder, as it renders."""
    exists = lambda p: p is not None and (p in files or p in dirs)  # noqa: E731
    folder = Path(rel).parent
    top = {f.split("/")[0] for f in files}
    here = {f[len(folder.as_posix()) + 1:].split("/")[0] for f in files
            if folder != Path(".") and f.startswith(folder.as_posix() + "/")}
    bad: list[tuple[int, str]] = []
    for line, piece in _pieces(rel, text):
        at = lambda pos: line + piece.count("\n", 0, pos)  # noqa: E731
        for m in _TOKEN.finditer(piece):
            for token in m.group(1).rstrip(".,:;").split(","):
                if not token or _PATTERN.search(token):
                    continue
                first = token.split("/")[0]
                if first in (".", ".."):
                    if not exists(_resolve(folder, token)):
                        bad.append((at(m.start()), token))
                elif first in top or first in here:
                    if not (exists(_resolve(Path("."), token)) or exists(_resolve(folder, token))):
                        bad.append((at(m.start()), token))
        if rel.endswith(".md"):
            for m in _LINK.finditer(piece):
                target = m.group(1).split("#")[0]
                if target and not re.match(r"[a-z]+:", target) and not exists(_resolve(folder, target)):
                    bad.append((at(m.start()), target))
    return bad


def _read_by_the_path_test(files: set[str]) -> list[str]:
    return sorted(f for f in files if f.endswith(".md")
                  or (f.startswith(_SOURCE_DIRS) and f.endswith(_SOURCE_KINDS)))


def test_no_doc_or_comment_names_a_path_that_is_not_in_the_tree() -> None:
    files, dirs = _tree()
    found = {(rel, line, path) for rel in _read_by_the_path_test(files)
             for line, path in dangling_paths(rel, (REPO / rel).read_text(), files, dirs)}
    dangling = sorted(f"{rel}:{line}: {path}" for rel, line, path in found if (rel, path) not in _ALLOWED)
    assert dangling == [], "paths that are not in the tree:\n" + "\n".join(dangling)
    stale = sorted(k for k in _ALLOWED if k not in {(rel, path) for rel, _, path in found})
    assert stale == [], f"allowed paths no longer named (take them off _ALLOWED): {stale}"


def test_the_path_recogniser() -> None:
    files = {"docs/a.md", "docs/figures/f.png", "bench/README.md", "bench/results/r.md", "cpp/src/x.cpp"}
    dirs = {"docs", "docs/figures", "bench", "bench/results", "cpp", "cpp/src"}
    bad = lambda rel, text: [p for _, p in dangling_paths(rel, text, files, dirs)]  # noqa: E731
    assert bad("README.md", "see docs/a.md, cpp/src/ and `cpp/src/x.cpp`.") == []
    assert bad("README.md", "see docs/b.md and cpp/src/y.cpp") == ["docs/b.md", "cpp/src/y.cpp"]
    # Not claims about the tree: URLs, absolute and ignored paths, units, archive members, globs.
    assert bad("README.md", "https://x.org/docs/b.md /tmp/docs/b.md build/lib rad/s "
                            "resources/start_values.txt cpp/src/*.cpp docs/{a,b}.md docs/all-YYYY-MM-DD.md") == []
    # From the file's own folder: a bare token, and links as they render.
    assert bad("bench/README.md", "results/r.md results/q.md") == ["results/q.md"]
    assert bad("docs/a.md", "![f](figures/f.png) [a](../bench/README.md)") == []
    assert bad("docs/a.md", "![f](docs/figures/f.png) [r](#anchor) [u](https://x.org/y)") == ["docs/figures/f.png"]
    # In sources, only comments and docstrings are read.
    assert bad("cpp/src/x.cpp", 'f("docs/b.md"); // see docs/c.md\n/* and docs/d.md */') == ["docs/c.md", "docs/d.md"]
    assert bad("bench/x.py", '"""docs/b.md"""\nx = "docs/c.md"  # docs/d.md\n') == ["docs/b.md", "docs/d.md"]


# ---------------------------------------------------------------------------------------------
def test_bench_record_writes_a_dated_results_file(tmp_path, capsys) -> None:
    """`python -m bench all --record` (parsed here, not run: that is minutes of timing) copies its
    results.md to bench/results/all-YYYY-MM-DD.md with the command, never over an earlier one."""
    from bench import __main__ as bench_main, report

    with pytest.raises(SystemExit) as e:
        bench_main.main(["all", "--record", "--help"])
    assert e.value.code == 0 and "--record" in capsys.readouterr().out
    assert report.RESULTS == REPO / "bench" / "results"
    res = {"machine": {"date": "2026-12-21T09:30:00+00:00"}, "command": "python -m bench all --record",
           "wall_s": 149.2}
    text = "# tsr_rt bench\n\nMachine: ...\n\n## Targets\n"
    first = report.record(res, text, "all", tmp_path)
    second = report.record(res, text, "all", tmp_path)
    assert (first.name, second.name) == ("all-2026-12-21.md", "all-2026-12-21-2.md")
    assert first.read_text() == ("# tsr_rt bench\n\nPrinted by `python -m bench all --record` (149 s wall).\n\n"
                                 "Machine: ...\n\n## Targets\n")
