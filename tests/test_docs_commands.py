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

import csv
import json
import os
import re
import subprocess
import sys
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


_RUNS: dict[Path, Path] = {}


def run_page(page: Path, tmp_path_factory) -> Path:
    """Run a page's blocks once per session; its working directory."""
    if page in _RUNS:
        return _RUNS[page]
    work = tmp_path_factory.mktemp(page.stem)
    env = dict(os.environ)
    path = [str(_bin_dir(work)), str(Path(sys.executable).parent), os.environ.get("PATH", "")]
    env["PATH"] = os.pathsep.join(path)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    env.setdefault("MPLBACKEND", "Agg")
    for b in blocks(page):
        if b.skip:
            continue
        r = subprocess.run(
            ["bash", "-e", "-o", "pipefail", "-c", b.script()],
            cwd=work,
            env=env,
            capture_output=True,
            text=True,
            timeout=BLOCK_TIMEOUT_S,
        )
        assert r.returncode == 0, (
            f"{page.relative_to(ROOT)}:{b.line}: block failed (exit {r.returncode})\n"
            f"{b.script()}\n--- stdout\n{r.stdout[-3000:]}\n--- stderr\n{r.stderr[-3000:]}"
        )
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
