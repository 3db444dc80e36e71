"""The site's example pages (docs/examples/NAME.ipynb, written by
tools/build_examples.py) are up to date with the examples (examples/NAME.py).

Cheap: nothing is executed here (tests/test_examples.py runs the examples).
Each example has a page in the navigation; each page's cells are its example's
(read by jupytext), code and markdown, with the build's size note after the
title; every code cell ran, without an error, and the page stays small.
Rerun `python tools/build_examples.py NAME` after changing an example.
"""

from __future__ import annotations

import copy
from pathlib import Path

import pytest
import yaml
from conftest import load_tool

jupytext = pytest.importorskip("jupytext")
nbformat = pytest.importorskip("nbformat")

ROOT = Path(__file__).resolve().parents[1]
PAGES = ROOT / "docs" / "examples"
MAX_BYTES = 1_000_000


@pytest.fixture(scope="module")
def tool():
    return load_tool("build_examples")


def differences(example: Path, page) -> list[str]:
    """How the notebook PAGE differs from the example's cells (empty: up to date)."""
    want = [(c.cell_type, c.source) for c in jupytext.read(example).cells]
    have = [(c.cell_type, c.source) for c in page.cells]
    notes = [i for i, (k, src) in enumerate(have) if k == "markdown" and "build_examples" in src]
    if notes != [1]:
        return [f"the size note should be cell 1 alone, found at {notes}"]
    del have[1]
    out = [f"{len(have)} cells, the example has {len(want)}"] if len(have) != len(want) else []
    for i, (w, h) in enumerate(zip(want, have, strict=False)):
        if w != h:
            out.append(f"cell {i + (i >= 1)} ({h[0]}) differs from the example's cell {i} ({w[0]})")
    return out


def _read(name: str):
    return nbformat.read(PAGES / f"{name}.ipynb", as_version=4)


def test_every_example_has_a_page_in_the_navigation(tool):
    names = {p.stem for p in tool.examples()}
    assert len(names) >= 3
    assert {p.stem for p in PAGES.glob("*.ipynb")} == names, "run python tools/build_examples.py"
    nav = yaml.safe_load((ROOT / "mkdocs.yml").read_text())["nav"]
    (examples,) = [e["Examples"] for e in nav if isinstance(e, dict) and "Examples" in e]
    assert sorted(v for e in examples for v in e.values()) == [
        f"examples/{n}.ipynb" for n in sorted(names)
    ]


@pytest.mark.parametrize(
    "example", sorted((ROOT / "examples").glob("[0-9][0-9]_*.py")), ids=lambda p: p.stem
)
def test_page_is_the_example_executed(example):
    page = _read(example.stem)
    problems = differences(example, page)
    assert not problems, (
        f"docs/examples/{example.stem}.ipynb is out of date ({'; '.join(problems)}): "
        f"run python tools/build_examples.py {example.stem}"
    )
    code = [c for c in page.cells if c.cell_type == "code"]
    assert code and all(c.execution_count for c in code), "a code cell did not run"
    assert not [o for c in code for o in c.outputs if o.output_type == "error"]
    assert any("image/png" in o.get("data", {}) for c in code for o in c.outputs), "no figure"
    assert (PAGES / f"{example.stem}.ipynb").stat().st_size < MAX_BYTES


def test_a_changed_example_is_detected(tmp_path):
    example = ROOT / "examples" / "01_paper_case.py"
    page = _read(example.stem)
    assert differences(example, page) == []
    edited = tmp_path / example.name
    edited.write_text(example.read_text().replace("RUNS = int(", "RUNS = 2 * int(", 1))
    assert differences(edited, page) == ["cell 2 (code) differs from the example's cell 1 (code)"]
    shorter = copy.deepcopy(page)
    shorter.cells.pop()
    n = len(page.cells) - 1
    assert differences(example, shorter) == [f"{n - 1} cells, the example has {n}"]
    unnoted = copy.deepcopy(page)
    del unnoted.cells[1]
    assert differences(example, unnoted) == ["the size note should be cell 1 alone, found at []"]


def test_size_note_says_how_it_ran(tool):
    assert "default sampling sizes" in tool.size_note(None)
    assert "full-length flights" in tool.size_note(None)
    assert "`SEPMJ_EXAMPLE_SHORT=1`" in tool.size_note(None, short=True)
    note = tool.size_note(500, 61.0)
    assert "`SEPMJ_EXAMPLE_RUNS=500`" in note and "in 61 s" in note
