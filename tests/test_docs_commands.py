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

Every `sepmj ...` in the inline code of every page's prose and of the examples'
markdown cells is checked too (`check_inline`, at the end): a full command runs
up to its first flight, a synopsis or a mention through its command's parser.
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
import tempfile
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


# ----------------------------------------------------------------------------
# Every `sepmj ...` named in the prose (inline code) of the pages and of the
# examples' markdown cells
#
# A command written out in full is run (`check_inline`): `sepmj init` for real,
# every other command up to its first flight, where `reached_first_flight` stops
# it (the engines' `run` and the campaign loop `sepmj.uq.runner.run_tasks`): its
# options parsed, its scenario loaded with its --set, its events, outputs and
# option combinations checked, as the command checks them before it computes.
# A scenario file it names that is not there yet (`my_case.toml`) is first
# written by `sepmj init`, as the reader would have. A command that takes the
# output of an earlier one (`record`, `compare`, `--from`, `--resume`), or a
# synopsis (`[--out DIR]`, `KEY=V`, `...`), is checked by its command's
# parser alone: the command exists and takes each option it names.

INLINE = re.compile(r"(?<!`)`(sepmj(?: [^`]*)?)`(?!`)")
PLACEHOLDER = re.compile(
    r"\.\.\.|[\[\]|]|<[a-z_]+>|(?:^|[^a-z0-9_])[A-Z][A-Z0-9_]*(?:$|[^a-z0-9_])"
)
NEEDS_OUTPUT = ("record", "compare")
NEEDS_OUTPUT_OPTIONS = ("--from", "--resume")
# What a command needs beyond argparse's required arguments: one of these options.
REQUIRED = {"sweep": ("--grid",)}
EXAMPLES_DIR = ROOT / "examples"
PROSE_PAGES = sorted(DOCS.rglob("*.md"))
EXAMPLES = sorted(EXAMPLES_DIR.glob("[0-9][0-9]_*.py"))


def _prose(text: str) -> str:
    """A page's text outside fenced blocks, each paragraph on one line."""
    out, fenced = [], False
    for ln in text.splitlines():
        if re.match(r"^\s*(```|~~~)", ln):
            fenced = not fenced
            out.append("")
            continue
        out.append("" if fenced else ln.strip())
    return "\n".join(" ".join(p.split("\n")) for p in "\n".join(out).split("\n\n"))


def _markdown_cells(example: Path) -> str:
    """The text of an example's markdown cells (jupytext percent format)."""
    out, md = [], False
    for ln in example.read_text().splitlines():
        if ln.startswith("# %%"):
            md = ln.strip() == "# %% [markdown]"
            out.append("")
        elif md:
            out.append(ln[2:] if ln.startswith("# ") else ln.lstrip("#"))
    return "\n".join(out)


def inline_commands(text: str) -> list[str]:
    """The `sepmj ...` commands in the inline code of markdown text (tables' \\| unescaped)."""
    return [m.group(1).replace("\\|", "|") for m in INLINE.finditer(_prose(text))]


def is_synopsis(cmd: str) -> bool:
    return bool(PLACEHOLDER.search(cmd.split(None, 1)[1] if " " in cmd else ""))


def _subparsers():
    from sepmj.cli.main import build_parser

    parser = build_parser()
    return next(a for a in parser._actions if a.dest == "command").choices


def synopsis_problems(cmd: str) -> list[str]:
    """What the parser of cmd's command does not take: the command, or an option."""
    words = cmd.replace("|", " ").replace("[", " ").replace("]", " ").split()[1:]
    subs = _subparsers()
    if not words:
        return []
    if words[0].startswith("-"):
        return [] if words[0] in ("-h", "--help") else [f"{cmd}: sepmj itself takes no {words[0]}"]
    if words[0] == "...":  # `sepmj ... --set`: an option of any command
        name, parsers = "any command", list(subs.values())
    elif words[0] not in subs:
        return [f"{cmd}: no command {words[0]!r}"]
    else:
        name, parsers = f"sepmj {words[0]}", [subs[words[0]]]
    opts = {o for sub in parsers for a in sub._actions for o in a.option_strings}
    return [
        f"{cmd}: {name} takes no {w.split('=')[0]}"
        for w in words[1:]
        if w.startswith("--") and w.split("=")[0] not in opts
    ]


class ReachedFirstFlight(BaseException):
    """The command got past its checks to its first flight (a BaseException: no
    `except Exception` on the way turns it into an error)."""


@contextlib.contextmanager
def reached_first_flight():
    """Stop a command where it would fly its first world, in process or in a pool."""
    from sepmj.sim.engine import Engine
    from sepmj.sim.nbody.engine import VehicleEngine
    from sepmj.uq import runner

    def stop(*a, **k):
        raise ReachedFirstFlight

    saved = (Engine.run, VehicleEngine.run, runner.run_tasks)
    Engine.run = VehicleEngine.run = runner.run_tasks = stop
    try:
        yield
    finally:
        Engine.run, VehicleEngine.run, runner.run_tasks = saved


def _positionals(argv: list[str]) -> list[str]:
    """The positional arguments of a command's argv (an option's value is not one;
    `sepmj --help`, no command, has none)."""
    sub = _subparsers().get(argv[0])
    if sub is None:
        return []
    takes_value = {o for a in sub._actions if a.nargs != 0 for o in a.option_strings}
    out, skip = [], False
    for w in argv[1:]:
        if skip:
            skip = False
        elif w.startswith("-"):
            skip = w in takes_value
        else:
            out.append(w)
    return out


def _parses(argv: list[str]) -> tuple[bool, str | None]:
    """(whether argv is a full command, the parser's error): a mention, which
    lacks an argument its command requires (`sepmj reliability --event`, `sepmj
    simulate --set`, `sepmj sweep --method fosm`), is not one; its error is None
    if the parser takes what it gives."""
    from sepmj.cli.main import build_parser

    err = io.StringIO()
    try:
        with contextlib.redirect_stderr(err):
            build_parser().parse_args(argv)
    except SystemExit as e:
        msg = err.getvalue()
        if not e.code:
            return True, None  # --help
        if re.search(r"arguments are required|expected one argument", msg):
            return False, None
        return False, msg.strip().splitlines()[-1]
    needs = REQUIRED.get(argv[0], ())
    return (not needs or bool(set(needs) & set(argv))), None


def check_inline(cmd: str, work: Path, env: dict) -> str | None:
    """Check one inline command: None, or what is wrong. A full command runs
    (`sepmj init`) or runs to its first flight, in a fresh folder of work."""
    if cmd.strip() == "sepmj":
        return None
    if is_synopsis(cmd):
        return "; ".join(synopsis_problems(cmd)) or None
    argv = shell_argv(cmd, work, env)
    names = "; ".join(synopsis_problems(cmd))
    if names or argv[0] in NEEDS_OUTPUT or set(argv) & set(NEEDS_OUTPUT_OPTIONS):
        return names or None
    full, why = _parses(argv)
    if not full:
        return f"{cmd}: exit 2, {why}" if why else None
    run_dir = Path(tempfile.mkdtemp(prefix="cmd", dir=work))
    if argv[0] != "init":
        for a in _positionals(argv):
            if a.endswith(".toml") and not (run_dir / a).exists():
                rc, _, err = run_sepmj(["init", a], run_dir, env)
                assert rc == 0, err
    try:
        with reached_first_flight():
            rc, out, err = run_sepmj(argv, run_dir, env)
    except ReachedFirstFlight:
        return None
    return None if rc == 0 else f"{cmd}: exit {rc}\n{(out + err)[-1500:]}"


def test_inline_commands_are_found():
    text = (
        "Run `sepmj init --list`, then\n`sepmj mc fairing\n--runs 20`; not `sepmj.load`,\n\n"
        "| a | `sepmj mc --sampler sobol\\|lhs` |\n\n```bash\nsepmj fosm\n```\n"
    )
    assert inline_commands(text) == [
        "sepmj init --list", "sepmj mc fairing --runs 20", "sepmj mc --sampler sobol|lhs",
    ]  # fmt: skip
    assert is_synopsis("sepmj mc --until TARGET") and is_synopsis("sepmj fosm --set KEY=V ...")
    assert not is_synopsis(
        "sepmj reliability fairing --event 'payload-fairing_left:clearance@1<0.5'"
    )
    assert synopsis_problems("sepmj mc [--runs N] [--nosuch X]") == [
        "sepmj mc [--runs N] [--nosuch X]: sepmj mc takes no --nosuch"
    ]
    assert "no command 'nosuch'" in synopsis_problems("sepmj nosuch")[0]
    assert len(inline_commands(_markdown_cells(ROOT / "examples" / "02_your_vehicle.py"))) >= 2


@pytest.mark.parametrize(
    "cmd",
    [
        "sepmj init fairing my_vehicle.toml",  # example 02 on main: exit 2
        "sepmj simulate --set nosuch.key=1",
        "sepmj reliability fairing --event 'nosuch@1<0.5'",
        "sepmj mc nosuch_scenario",
    ],
)
def test_a_broken_inline_command_is_reported(cmd, tmp_path):
    problem = check_inline(cmd, tmp_path, page_env(tmp_path))
    assert problem is not None and "exit 2" in problem, problem


def test_a_good_inline_command_passes_without_flying(tmp_path):
    env = page_env(tmp_path)
    assert check_inline("sepmj mc my_case.toml --runs 2000", tmp_path, env) is None
    (case,) = tmp_path.glob("cmd*/my_case.toml")  # written by init first, as a reader would
    assert not list(tmp_path.glob("cmd*/sepmj-mc/samples.npz"))  # stopped before any chunk
    assert check_inline("sepmj init --list", tmp_path, env) is None
    assert check_inline("sepmj reliability --event", tmp_path, env) is None  # a mention
    assert "invalid choice" in check_inline("sepmj sweep --method nosuch", tmp_path, env)


def _inline_sources() -> list[tuple[str, str]]:
    pages = [(str(p.relative_to(ROOT)), p.read_text()) for p in PROSE_PAGES]
    examples = [(str(p.relative_to(ROOT)), _markdown_cells(p)) for p in EXAMPLES]
    return [(name, text) for name, text in pages + examples if inline_commands(text)]


@pytest.mark.parametrize("source", _inline_sources(), ids=lambda s: s[0])
def test_inline_commands_in_the_prose_run(source, tmp_path):
    name, text = source
    env = page_env(tmp_path)
    problems = [
        p for cmd in dict.fromkeys(inline_commands(text)) if (p := check_inline(cmd, tmp_path, env))
    ]
    assert not problems, f"{name}: commands in its prose that fail:\n" + "\n".join(problems)
