"""The documentation site as a reader sees it: `mkdocs build --strict` passes, and
no list renders as a run-on paragraph.

- The site is built once per session (`site`): mkdocs.yml sets strict, so a broken
  link, a page missing from the navigation or any other warning fails the build.
- Python-Markdown (mkdocs.yml's `markdown_extensions`) nests a list only under 4
  spaces of indentation, and starts a list only after a blank line. A nested list
  indented by 2 or 3 spaces is folded into its parent's paragraph, with its "- "
  printed as text, or flattened into the parent list; a list glued to the line
  before it is printed as text. The build passes either way, so these tests look
  at the HTML (no list marker at the start of a line of a paragraph) and at the
  sources (nested items indented by multiples of 4; a list after a blank line).
"""

from __future__ import annotations

import importlib.util
import os
import re
import subprocess
import sys
from html.parser import HTMLParser
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
SOURCES = sorted(DOCS.rglob("*.md"))
# A list marker at the start of a line: "- ", "* ", "+ " or "12. ".
MARKER = re.compile(r"(?:^|\n)[ \t]*(?:[-*+]|\d+\.)[ \t]+\S")
ITEM = re.compile(r"^( *)(?:[-*+]|\d+\.) ")
FENCE = re.compile(r"^\s*(```|~~~)")


@pytest.fixture(scope="session")
def site(tmp_path_factory) -> Path:
    """`mkdocs build --strict` into a temporary directory, once per session."""
    if importlib.util.find_spec("mkdocs") is None:
        pytest.fail("mkdocs is not installed: pip install '.[test]'")
    out = tmp_path_factory.mktemp("site")
    r = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(out)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "NO_MKDOCS_2_WARNING": "1"},  # Material's banner about MkDocs 2
    )
    assert r.returncode == 0, r.stdout + r.stderr
    assert "WARNING -" not in r.stderr, r.stderr
    return out


class _Paragraphs(HTMLParser):
    """The text of every <p>, less its code (`<code>`, `<pre>`)."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.paragraphs: list[str] = []
        self._open: list[str] | None = None
        self._code = 0

    def handle_starttag(self, tag, attrs):
        if tag == "p":
            self._open = []
        elif tag in ("code", "pre", "script", "style"):
            self._code += 1

    def handle_endtag(self, tag):
        if tag == "p" and self._open is not None:
            self.paragraphs.append("".join(self._open))
            self._open = None
        elif tag in ("code", "pre", "script", "style"):
            self._code = max(0, self._code - 1)

    def handle_data(self, data):
        if self._open is not None and not self._code:
            self._open.append(data)


def run_on_lists(html: str) -> list[str]:
    """The paragraphs of an HTML page that hold a list marker at a line's start."""
    p = _Paragraphs()
    p.feed(html)
    return [t for t in p.paragraphs if MARKER.search(t)]


def badly_indented(text: str) -> list[tuple[int, str]]:
    """(line, reason) for each list line Python-Markdown would not read as meant:
    a nested item not indented by a multiple of 4 spaces, or an item right under
    a paragraph (one not begun by an item: a blank line must come between)."""
    out: list[tuple[int, str]] = []
    lines = text.split("\n")
    fenced, from_item = False, True
    for i, ln in enumerate(lines):
        if FENCE.match(ln):
            fenced, from_item = not fenced, True
            continue
        if fenced:
            continue
        m = ITEM.match(ln)
        prev = lines[i - 1] if i else ""
        if m:
            if len(m.group(1)) % 4:
                out.append((i + 1, f"nested item indented by {len(m.group(1))} spaces, not 4"))
            elif prev.strip() and not from_item and not prev.lstrip().startswith(("|", "<!--")):
                out.append((i + 1, "a list item right under a paragraph: add a blank line"))
            from_item = True
        elif ln.strip() and not prev.strip():
            from_item = False
    return out


def _markdown(text: str) -> str:
    """text rendered by Python-Markdown with mkdocs.yml's extensions."""
    import markdown

    cfg = yaml.safe_load((ROOT / "mkdocs.yml").read_text())
    exts = [e if isinstance(e, str) else next(iter(e)) for e in cfg["markdown_extensions"]]
    return markdown.markdown(text, extensions=exts)


FLAT = "- **Faults.**\n  - a worker dies;\n  - a chunk is lost.\n"
RUN_ON = "- **MJCF**.\n\n    MuJoCo's gravity is off.\n- **Models**.\n"
NESTED = (
    "- **Faults.**\n    - a worker dies;\n    - a chunk is lost.\n\n    More.\n\n- **Models**.\n"
)
GLUED = "**The Earth.** It is:\n- flat;\n- round.\n"


def test_the_checks_catch_what_python_markdown_folds():
    assert "<li>a worker dies;</li>" in _markdown(FLAT)  # flattened: a sibling of Faults
    assert run_on_lists(_markdown(RUN_ON)) and run_on_lists(_markdown(GLUED))
    assert not run_on_lists(_markdown(NESTED))
    assert "<ul>\n<li>a worker dies" in _markdown(NESTED)  # nested, as meant
    assert not run_on_lists(_markdown("- a\n- b\n\nSee `- x` and a - dash.\n"))
    assert badly_indented(FLAT) == [(2, "nested item indented by 2 spaces, not 4")] + [
        (3, "nested item indented by 2 spaces, not 4")
    ]
    assert badly_indented("1. **Sites.**\n   - hinge;\n") == [
        (2, "nested item indented by 3 spaces, not 4")
    ]
    glued = "a list item right under a paragraph: add a blank line"
    assert badly_indented(GLUED) == [(2, glued)] and badly_indented(RUN_ON) == [(4, glued)]
    assert badly_indented(NESTED) == [] and badly_indented("```\n  - in code\n```\n") == []


@pytest.mark.parametrize("page", SOURCES, ids=lambda p: str(p.relative_to(DOCS)))
def test_lists_in_the_sources_are_indented_for_python_markdown(page):
    bad = badly_indented(page.read_text())
    assert not bad, "\n".join(f"{page.relative_to(ROOT)}:{n}: {why}" for n, why in bad)


@pytest.mark.slow
def test_site_builds_strict(site):
    """No warning, and the pages and pictures are there."""
    for page in ("tutorial", "reference/cli", "reference/scenario", "reference/outputs"):
        assert (site / page / "index.html").exists(), page
    assert (site / "paper_case_line_stretch.png").exists()
    html = (site / "tutorial" / "index.html").read_text()
    assert "paper_case_line_stretch.png" in html


@pytest.mark.slow
def test_no_list_renders_as_a_paragraph(site):
    """Every page of the built site, the examples and the API reference included."""
    pages = sorted(site.rglob("*.html"))
    assert len(pages) > 25
    bad = [
        f"{p.relative_to(site)}: {t.strip()[:120]!r}"
        for p in pages
        for t in run_on_lists(p.read_text())
    ]
    assert not bad, "list markers printed as text:\n" + "\n".join(bad)
