"""Every shell block of the tutorial and the how-to guides runs, and every output
it writes is documented.

Each page's ```bash blocks run in order in one fresh temporary directory, with
`sepmj` and `python` meaning this checkout's package and interpreter. An HTML
comment just before a block changes it for the test (docs/how-to/index.md):

    <!-- test: OLD => NEW -->     replace the text OLD by NEW (it must occur)
    <!-- test: skip REASON -->    do not run the block

After the run, each JSON and CSV file the commands wrote is checked against the
output reference (`sepmj.core.outputdoc`, docs/reference/outputs.md): a key or a
column that is not documented fails the test, and so does a file whose name is not.
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import os
import re
import shlex
import subprocess
import sys
import traceback
from dataclasses import dataclass, field
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
PAGES = [DOCS / "tutorial.md", *sorted((DOCS / "how-to").glob("*.md"))]
SHELLS = ("bash", "sh", "console", "shell")
BLOCK_TIMEOUT_S = 600


@dataclass
class Block:
    page: Path
    line: int
    text: str
    replace: list[tuple[str, str]] = field(default_factory=list)
    skip: str = ""

    def script(self) -> str:
        s = self.text
        for old, new in self.replace:
            assert old in s, f"{self.page.name}:{self.line}: marker text {old!r} not in the block"
            s = s.replace(old, new)
        return s


def blocks(page: Path) -> list[Block]:
    """The shell blocks of a page, with the test markers just before each."""
    out: list[Block] = []
    pending: list[str] = []
    lines = page.read_text().splitlines()
    i = 0
    while i < len(lines):
        ln = lines[i]
        m = re.match(r"^<!-- test: (.*) -->$", ln.strip())
        if m:
            pending.append(m.group(1))
        fence = re.match(r"^```(\w*)", ln)
        if fence:
            j = i + 1
            while not lines[j].startswith("```"):
                j += 1
            if fence.group(1) in SHELLS:
                b = Block(page, i + 1, "\n".join(lines[i + 1 : j]) + "\n")
                for mark in pending:
                    if mark.startswith("skip"):
                        b.skip = mark[4:].strip() or "marked skip"
                    else:
                        old, sep, new = mark.partition(" => ")
                        assert sep, f"{page.name}:{i}: bad test marker {mark!r}"
                        b.replace.append((old, new))
                out.append(b)
            elif pending:
                raise AssertionError(f"{page.name}:{i + 1}: test marker before a non-shell block")
            pending = []
            i = j
        elif ln.strip() and not m:
            if pending:
                raise AssertionError(f"{page.name}:{i + 1}: test marker not just before a block")
        i += 1
    return out


def _bin_dir(tmp: Path) -> Path:
    """`sepmj` and `python` for the blocks: this interpreter and this checkout."""
    d = tmp / ".bin"
    d.mkdir(exist_ok=True)
    (d / "sepmj").write_text(f'#!/bin/sh\nexec "{sys.executable}" -m sepmj "$@"\n')
    (d / "python").write_text(f'#!/bin/sh\nexec "{sys.executable}" "$@"\n')
    for f in d.iterdir():
        f.chmod(0o755)
    return d


# ----------------------------------------------------------------------------
# Running a block: its `sepmj` commands in this process where that is the same


# Programs that leave no state in the shell (no variable, directory, trap or job):
# a block made only of these can run one command at a time.
STATELESS = {"sepmj", "python", "head", "tail", "ls", "cat", "sed", "grep", "echo", "cut", "tr",
             "wc", "sort", "test", "true", "false"}  # fmt: skip
OPERATORS = {"|", "||", "&&", ";", "!"}


def _tokens(cmd: str) -> list[str]:
    """Shell words and operators of one command (ValueError: a quote left open)."""
    lex = shlex.shlex(cmd, posix=True, punctuation_chars=True)
    lex.whitespace_split = True
    return list(lex)


def commands(script: str) -> list[str] | None:
    """A block's top-level commands, each with its continuation lines, multi-line
    quotes and here-document; None where running them one by one, each in its own
    shell, could differ from running the block in one shell: a variable, `cd`,
    `trap`, a background job, a subshell or any program not in STATELESS."""
    lines = script.splitlines()
    out: list[str] = []
    i = 0
    while i < len(lines):
        cmd = lines[i]
        i += 1
        while True:
            if cmd.endswith("\\") and i < len(lines):
                cmd += "\n" + lines[i]
                i += 1
                continue
            try:
                toks = _tokens(cmd)
            except ValueError:  # a quoted string goes on on the next line
                if i >= len(lines):
                    return None
                cmd += "\n" + lines[i]
                i += 1
                continue
            break
        if not toks:
            continue  # blank or comment
        here = re.search(r"<<-?\s*(['\"]?)(\w+)\1", cmd)
        if here:
            while i < len(lines) and lines[i].strip() != here.group(2):
                cmd += "\n" + lines[i]
                i += 1
            if i >= len(lines):
                return None
            cmd += "\n" + lines[i]
            i += 1
            toks = _tokens(cmd.split("\n", 1)[0])
        program = True  # the next word names a program
        for t in toks:
            if program and t not in STATELESS:
                return None
            if set(t) <= set("();<>|&!") and t not in OPERATORS and not set(t) <= set("<>"):
                return None  # &, a subshell, ...
            program = t in OPERATORS
        out.append(cmd)
    return out


def in_process(cmd: str) -> bool:
    """Whether a command is one plain `sepmj` call (no pipe, redirection or
    operator), which `run_sepmj` runs here as the shell would have run it."""
    toks = _tokens(cmd.split("\n", 1)[0] if "<<" in cmd else cmd)
    return toks[0] == "sepmj" and not any(set(t) <= set("();<>|&!") for t in toks)


def shell_argv(cmd: str, work: Path, env: dict) -> list[str]:
    """The arguments the shell passes to `sepmj` in cmd: bash itself expands the
    quotes, escapes and continuation lines (a function in place of the program)."""
    r = subprocess.run(
        ["bash", "-e", "-c", 'sepmj() { printf "%s\\0" "$@"; }\n' + cmd],
        cwd=work, env=env, capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert r.returncode == 0, f"{cmd!r}: {r.stderr}"
    return r.stdout.split("\0")[:-1]


# Commands that stay in a fresh process: rendering binds OpenGL when MuJoCo is
# imported, and this process imported it without (sepmj.cli.main, tests/test_render.py).
NEEDS_PROCESS = ("render",)


def run_sepmj(argv: list[str], work: Path, env: dict) -> tuple[int, str, str]:
    """`sepmj ARGV` in this process, in directory work with environment env:
    its exit status (as `python -m sepmj` would exit), stdout and stderr.
    The directory and the environment are put back afterwards."""
    from sepmj.cli.main import main

    saved_env, saved_cwd = dict(os.environ), os.getcwd()
    out, err = io.StringIO(), io.StringIO()
    try:
        os.environ.clear()
        os.environ.update(env)
        os.chdir(work)
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                rc = main(argv)
            except SystemExit as e:  # argparse
                rc = e.code
            except Exception:
                traceback.print_exc()
                rc = 1
    finally:
        os.chdir(saved_cwd)
        os.environ.clear()
        os.environ.update(saved_env)
    if rc is None:
        rc = 0
    elif not isinstance(rc, int):  # sys.exit("message")
        print(rc, file=err)
        rc = 1
    return rc, out.getvalue(), err.getvalue()


def _bash(script: str, work: Path, env: dict) -> tuple[int, str, str]:
    r = subprocess.run(
        ["bash", "-e", "-o", "pipefail", "-c", script],
        cwd=work,
        env=env,
        capture_output=True,
        text=True,
        timeout=BLOCK_TIMEOUT_S,
    )
    return r.returncode, r.stdout, r.stderr


def run_block(script: str, work: Path, env: dict) -> tuple[int, str, str, str]:
    """Run one block as `bash -e -o pipefail` would: exit status, stdout, stderr
    and the command that failed ('' when none did, or the whole block ran in one
    shell). A plain `sepmj` call runs in this process (`run_sepmj`); the other
    commands in bash, a run of them in one shell; a block that keeps state in
    its shell (`commands` None) runs whole in one shell."""
    cmds = commands(script)
    if cmds is None:
        return (*_bash(script, work, env), "")
    outs, errs = [], []
    pending: list[str] = []

    def flush() -> tuple[int, str]:
        if not pending:
            return 0, ""
        text = "\n".join(pending) + "\n"
        pending.clear()
        rc, o, e = _bash(text, work, env)
        outs.append(o)
        errs.append(e)
        return rc, text

    for cmd in cmds:
        argv = shell_argv(cmd, work, env) if in_process(cmd) else None
        if argv is None or (argv and argv[0] in NEEDS_PROCESS) or "--frames" in argv:
            pending.append(cmd)
            continue
        rc, text = flush()
        if rc:
            return rc, "".join(outs), "".join(errs), text
        rc, o, e = run_sepmj(argv, work, env)
        outs.append(o)
        errs.append(e)
        if rc:
            return rc, "".join(outs), "".join(errs), cmd
    rc, text = flush()
    return rc, "".join(outs), "".join(errs), text if rc else ""


_RUNS: dict[Path, Path] = {}


def page_env(work: Path) -> dict:
    env = dict(os.environ)
    path = [str(_bin_dir(work)), str(Path(sys.executable).parent), os.environ.get("PATH", "")]
    env["PATH"] = os.pathsep.join(path)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    env.setdefault("MPLBACKEND", "Agg")
    return env


def run_blocks(page: Path, work: Path) -> None:
    """Run a page's blocks in order in work; AssertionError at the first that fails."""
    env = page_env(work)
    for b in blocks(page):
        if b.skip:
            continue
        rc, out, err, failed = run_block(b.script(), work, env)
        where = page.relative_to(ROOT) if page.is_relative_to(ROOT) else page
        assert rc == 0, (
            f"{where}:{b.line}: block failed (exit {rc})\n"
            f"{b.script()}\n--- failed command\n{failed}\n"
            f"--- stdout\n{out[-3000:]}\n--- stderr\n{err[-3000:]}"
        )


def run_page(page: Path, tmp_path_factory) -> Path:
    """Run a page's blocks once per session; its working directory."""
    if page in _RUNS:
        return _RUNS[page]
    work = tmp_path_factory.mktemp(page.stem)
    run_blocks(page, work)
    _RUNS[page] = work
    return work


def test_pages_and_markers_parse():
    assert (DOCS / "tutorial.md") in PAGES and len(PAGES) >= 8
    found = {p.name: blocks(p) for p in PAGES}
    assert len(found["tutorial.md"]) >= 8
    for name in ("vehicle.md", "aero-table.md", "disperse.md", "few-runs.md", "dask.md",
                 "replay.md", "trade-study.md"):  # fmt: skip
        assert any(not b.skip for b in found[name]), name
    for bs in found.values():
        for b in bs:
            b.script()  # every replacement's text occurs in its block


def test_markers_are_applied(tmp_path):
    page = tmp_path / "p.md"
    page.write_text(
        "text\n\n<!-- test: --runs 2000 => --runs 5 -->\n```bash\nsepmj mc --runs 2000\n```\n\n"
        "<!-- test: skip needs a cluster -->\n```bash\ndask scheduler\n```\n\n```text\nx\n```\n"
    )
    a, b = blocks(page)
    assert a.script() == "sepmj mc --runs 5\n" and not a.skip
    assert b.skip == "needs a cluster"
    page.write_text("<!-- test: --nope => x -->\n```bash\nsepmj mc\n```\n")
    with pytest.raises(AssertionError, match="not in the block"):
        blocks(page)[0].script()


def test_blocks_split_into_commands_only_without_shell_state():
    b = (
        "sepmj init a.toml \\\n  --scenario paper\n"
        "cat >> a.toml <<'T'\nx = 1\nT\n"
        'python -c "\nprint(1)\n"\n'
    )
    assert commands(b) == [
        "sepmj init a.toml \\\n  --scenario paper",
        "cat >> a.toml <<'T'\nx = 1\nT",
        'python -c "\nprint(1)\n"',
    ]
    assert [in_process(c) for c in commands(b)] == [True, False, False]
    assert commands("head -1 a.csv | tr ',' '\\n' | grep x  # a comment\n") is not None
    assert not in_process("sepmj simulate --out broken || echo $?")
    assert not in_process("sepmj simulate --out s > log.txt")
    for stateful in ("PORT=1\nsepmj mc\n", "cd x\nsepmj mc\n", "sepmj mc &\n", "trap 'x' EXIT\n",
                     "(sepmj mc)\n", "true && cd x\n", "export A=1\n"):  # fmt: skip
        assert commands(stateful) is None, stateful


def test_a_command_gets_the_shells_arguments(tmp_path):
    env = page_env(tmp_path)
    cmd = "sepmj reliability --event 'd_rel@3<safe' \\\n    --out \"a b\" --set x=$((1 + 1))"
    assert shell_argv(cmd, tmp_path, env) == [
        "reliability", "--event", "d_rel@3<safe", "--out", "a b", "--set", "x=2"
    ]  # fmt: skip


def test_in_process_exit_codes_are_the_programs(tmp_path):
    env = page_env(tmp_path)
    cwd, environ = os.getcwd(), dict(os.environ)
    assert run_sepmj(["init", "--list"], tmp_path, env)[0] == 0
    rc, _, err = run_sepmj(["simulate", "--set", "nosuch.key=1"], tmp_path, env)
    assert rc == 2 and "nosuch" in err and "Traceback" not in err
    assert run_sepmj(["nosuchcommand"], tmp_path, env)[0] == 2  # argparse
    assert os.getcwd() == cwd and dict(os.environ) == environ  # both put back


@pytest.mark.parametrize(
    "block",
    [
        "sepmj init a.toml\nsepmj simulate a.toml --set nosuch.key=1 --out s\nsepmj init b.toml\n",
        "sepmj init a.toml\nsepmj nosuchcommand\nsepmj init b.toml\n",
        "sepmj init a.toml\nls nosuch_dir\nsepmj init b.toml\n",
        "sepmj init a.toml\nsepmj init a.toml\nsepmj init b.toml\n",  # refuses to overwrite
        "sepmj init a.toml\nhead -1 nosuch.csv | tr , '\\n'\nsepmj init b.toml\n",  # pipefail
    ],
)
def test_a_broken_command_fails_its_page_and_stops_it(tmp_path, block):
    page = tmp_path / "page.md"
    page.write_text(f"```bash\n{block}```\n")
    work = tmp_path / "work"
    work.mkdir()
    with pytest.raises(AssertionError, match=r"page.md:1: block failed \(exit [12]\)"):
        run_blocks(page, work)
    assert (work / "a.toml").is_file() and not (work / "b.toml").exists()


@pytest.mark.slow
@pytest.mark.parametrize("page", PAGES, ids=[p.stem for p in PAGES])
def test_page_commands_run(page, tmp_path_factory):
    run_page(page, tmp_path_factory)


# ----------------------------------------------------------------------------
# Every output key documented


def json_keys(x, prefix: str = "") -> set[str]:
    """Dotted key paths of a JSON document; a list of objects contributes `[]`."""
    out: set[str] = set()
    if isinstance(x, dict) and x:
        for k, v in x.items():
            out |= json_keys(v, f"{prefix}.{k}" if prefix else k)
    elif isinstance(x, list) and x and all(isinstance(v, dict) for v in x):
        for v in x:
            out |= json_keys(v, prefix + "[]")
    elif prefix:
        out.add(prefix)
    return out


def undocumented_keys(path: Path) -> list[str]:
    from sepmj.core import outputdoc

    if path.suffix == ".json":
        keys = json_keys(json.loads(path.read_text()))
    else:
        with path.open(newline="") as f:
            keys = set(next(csv.reader(f)))
    return sorted(k for k in keys if not outputdoc.documented(path, k))


def test_key_matching_is_strict():
    from sepmj.core import outputdoc

    p = Path("sim/summary.json")
    assert outputdoc.documented(p, "tables_outside_grid.aero.booster.mach.fraction_of_steps")
    assert outputdoc.documented(p, "analysis_times[].d_rel_m")
    assert not outputdoc.documented(p, "analysis_times[].no_such_key")
    assert not outputdoc.documented(p, "no_such_key")
    assert not outputdoc.documented(Path("x/unknown.json"), "a")


@pytest.mark.slow
def test_every_output_written_by_the_pages_is_documented(tmp_path_factory):
    from sepmj.core import outputdoc

    checked = 0
    problems: list[str] = []
    for page in PAGES:
        work = run_page(page, tmp_path_factory)
        for f in sorted(work.rglob("*")):
            rel = f.relative_to(work)
            if not f.is_file() or len(rel.parts) < 2 or rel.parts[0].startswith("."):
                continue  # the pages' own inputs sit at the top; outputs in folders
            if outputdoc.entries(f) == []:
                problems.append(f"{page.name}: {rel}: no entry in sepmj.core.outputdoc")
                continue
            if f.suffix in (".json", ".csv"):
                checked += 1
                problems += [f"{page.name}: {rel}: {k}" for k in undocumented_keys(f)]
    assert checked >= 10
    assert not problems, "undocumented outputs:\n" + "\n".join(problems)
