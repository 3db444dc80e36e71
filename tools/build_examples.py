"""Execute the example notebooks (examples/*.py) and write them, with their
outputs, to docs/examples/NAME.ipynb for the documentation site.

    python tools/build_examples.py                       # all, at their default sizes
    python tools/build_examples.py 03_rare_event         # some of them
    python tools/build_examples.py --runs 500 04_sensitivity   # SEPMJ_EXAMPLE_RUNS=500
    python tools/build_examples.py --short 03_rare_event       # SEPMJ_EXAMPLE_SHORT=1

Each file is read by jupytext, executed by nbclient on the `python3` kernel in
a temporary working directory (its figures and files go there and are thrown
away) with matplotlib's inline backend, so each figure becomes a PNG output of
its cell, and written with no execution timestamps. The kernel imports sepmj
from this checkout (PYTHONPATH). mkdocs-jupyter renders the notebooks as they
are (`execute: false` in mkdocs.yml): rerun this after changing an example.

A markdown cell after the title says at which size the notebook ran. Needs
jupytext, nbclient and ipykernel (a `python3` kernel) beside sepmj and
matplotlib.
tests/test_examples_docs.py fails when a committed notebook's code differs from
its example, or an example has no notebook.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
DEST = ROOT / "docs" / "examples"
KERNEL = "python3"
SIZE_MARK = "<!-- build_examples: size -->"
INLINE = "module://matplotlib_inline.backend_inline"


def examples() -> list[Path]:
    return sorted(EXAMPLES.glob("[0-9][0-9]_*.py"))


def size_note(runs: int | None, seconds: float | None = None, short: bool = False) -> str:
    """The markdown of the cell saying at which size the notebook ran."""
    if runs is None:
        size = "at its default sampling sizes (no `SEPMJ_EXAMPLE_RUNS`)"
    else:
        size = f"with `SEPMJ_EXAMPLE_RUNS={runs}`"
    if short:
        flights = "flights cut at their first analysis time (`SEPMJ_EXAMPLE_SHORT=1`)"
    else:
        flights = "full-length flights"
    took = f", in {seconds:.0f} s" if seconds is not None else ""
    return (
        f"{SIZE_MARK}\n"
        f"> **How this page was made.** It is `examples/{{name}}` executed by "
        f"`tools/build_examples.py` {size}, {flights}{took}. Run the file yourself "
        f"as a script, or open it as a notebook with jupytext.\n"
    )


def build(path: Path, runs: int | None = None, short: bool = False, timeout: int = 3600):
    """The example at PATH, executed: an nbformat notebook with its outputs."""
    import jupytext
    import nbformat
    from nbclient import NotebookClient

    nb = jupytext.read(path)
    env = {
        "MPLBACKEND": INLINE,
        "PYTHONPATH": os.pathsep.join(filter(None, [str(ROOT), os.environ.get("PYTHONPATH")])),
        "SEPMJ_EXAMPLE_OUT": "example-out",
    }
    saved = {k: os.environ.get(k) for k in [*env, "SEPMJ_EXAMPLE_RUNS", "SEPMJ_EXAMPLE_SHORT"]}
    os.environ.update(env)
    if short:
        os.environ["SEPMJ_EXAMPLE_SHORT"] = "1"
    else:
        os.environ.pop("SEPMJ_EXAMPLE_SHORT", None)
    if runs is None:
        os.environ.pop("SEPMJ_EXAMPLE_RUNS", None)
    else:
        os.environ["SEPMJ_EXAMPLE_RUNS"] = str(runs)
    t0 = time.perf_counter()
    try:
        with tempfile.TemporaryDirectory(prefix="sepmj-example-") as tmp:
            client = NotebookClient(
                nb,
                timeout=timeout,
                kernel_name=KERNEL,
                resources={"metadata": {"path": tmp}},
                record_timing=False,
            )
            client.execute(cwd=tmp)
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    seconds = time.perf_counter() - t0
    note = size_note(runs, seconds, short).replace("{name}", path.name)
    nb.cells.insert(1, nbformat.v4.new_markdown_cell(note))
    for i, cell in enumerate(nb.cells):
        cell["id"] = f"cell-{i}"  # stable ids: a rebuild changes only what changed
        cell.get("metadata", {}).pop("execution", None)
    return nb, seconds


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("names", nargs="*", help="examples to build (default: all), e.g. 01_paper_case")
    ap.add_argument("--runs", type=int, help="SEPMJ_EXAMPLE_RUNS for them (default: unset)")
    ap.add_argument("--short", action="store_true", help="SEPMJ_EXAMPLE_SHORT=1: flights cut short")
    ap.add_argument("--timeout", type=int, default=3600, help="seconds per cell")
    args = ap.parse_args(argv)

    import nbformat

    paths = examples()
    if args.names:
        wanted = {n.removesuffix(".py") for n in args.names}
        unknown = wanted - {p.stem for p in paths}
        if unknown:
            ap.error(f"no such example: {', '.join(sorted(unknown))}")
        paths = [p for p in paths if p.stem in wanted]
    DEST.mkdir(parents=True, exist_ok=True)
    for p in paths:
        nb, seconds = build(p, args.runs, args.short, args.timeout)
        dest = DEST / f"{p.stem}.ipynb"
        nbformat.write(nb, dest)
        print(f"{dest.relative_to(ROOT)}: {seconds:.0f} s, {dest.stat().st_size / 1e3:.0f} kB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
