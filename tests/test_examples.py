"""The example notebooks (examples/*.py, jupytext percent format) run, at reduced
sizes, as plain Python: each in a fresh interpreter with the Agg backend, its
figures in a temporary directory.

SEPMJ_EXAMPLE_RUNS sets their Monte Carlo, importance-sampling and Sobol'
budgets, SEPMJ_EXAMPLE_SHORT=1 cuts each flight at its first analysis time.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted((ROOT / "examples").glob("[0-9][0-9]_*.py"))
FACADE = ("load", "check", "simulate", "fosm", "monte_carlo", "reliability", "sensitivity")

# What each notebook must print and draw: a line of its last result, its figures.
EXPECT = {
    "01_paper_case.py": (r"d_rel at 0\.6 s: MC \d+\.\d+ \+- \d", ["paper_run.png", "paper_mc.png"]),
    "02_your_vehicle.py": (r"must be > 0, got -1\.0", ["vehicle_run.png", "my_vehicle.toml"]),
    "03_rare_event.py": (r"at the design point: 2\d\.\d+ m", []),
    "04_sensitivity.py": (r"aero\.booster\.ca_scale +\d\.\d{3}", ["sobol.png"]),
}
SLOW = {"02_your_vehicle.py", "03_rare_event.py"}


def test_there_are_three_to_five_notebooks_in_percent_format():
    assert 3 <= len(EXAMPLES) <= 5
    assert {p.name for p in EXAMPLES} == set(EXPECT)
    for p in EXAMPLES:
        text = p.read_text()
        assert "format_name: percent" in text.split("# ---")[1], p.name
        assert text.count("# %% [markdown]") >= 2 and re.search(r"^# %%$", text, re.M), p.name


def test_jupytext_reads_each_as_a_notebook():
    """Where jupytext is installed (the docs build uses it): each file is a
    notebook of markdown and code cells, and its code is the file's code."""
    jupytext = pytest.importorskip("jupytext")
    for p in EXAMPLES:
        nb = jupytext.read(p)
        kinds = [c.cell_type for c in nb.cells]
        assert kinds[0] == "markdown" and kinds.count("code") >= 3, p.name
        code = "\n".join(c.source for c in nb.cells if c.cell_type == "code")
        assert "import sepmj" in code and compile(code, p.name, "exec")


def test_every_facade_function_is_used_in_an_example():
    text = "".join(p.read_text() for p in EXAMPLES)
    for name in FACADE:
        assert f"sepmj.{name}(" in text, name


def _run(path: Path, tmp_path: Path) -> str:
    env = dict(
        os.environ,
        MPLBACKEND="Agg",
        SEPMJ_EXAMPLE_RUNS="16",
        SEPMJ_EXAMPLE_SHORT="1",
        SEPMJ_EXAMPLE_OUT=str(tmp_path / "out"),
        PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]),
    )
    r = subprocess.run(
        [sys.executable, str(path)],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert r.returncode == 0, f"{path.name} failed:\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}"
    return r.stdout


@pytest.mark.parametrize(
    "path",
    [pytest.param(p, marks=[pytest.mark.slow] if p.name in SLOW else []) for p in EXAMPLES],
    ids=lambda p: p.name,
)
def test_the_notebook_runs(path, tmp_path):
    out = _run(path, tmp_path)
    line, files = EXPECT[path.name]
    assert re.search(line, out), out
    for f in files:
        assert (tmp_path / "out" / f).stat().st_size > 0, f
