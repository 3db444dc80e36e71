"""The architecture as a test.

* The import-linter contracts in pyproject.toml hold on the package: imports
  run one way, cli -> views -> uq -> exec -> sim -> physics -> core, and only
  views and the command line draw or record.
* The contracts cannot be bypassed: a copy of the package with one added back
  edge (physics importing the statistics), or statistics importing matplotlib,
  breaks them.
* No import circles, from the import graph of every module (top-level and
  function-level imports alike).
"""

from __future__ import annotations

import ast
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PKG = ROOT / "sepmj"


def _lint(root: Path) -> subprocess.CompletedProcess:
    """Run import-linter on the sepmj package under root, with root's pyproject.toml."""
    code = (
        "import sys; from importlinter.cli import lint_imports; "
        "sys.exit(lint_imports(config_filename='pyproject.toml', no_cache=True, no_logo=True))"
    )
    env = dict(os.environ, PYTHONPATH=str(root))
    return subprocess.run(
        [sys.executable, "-c", code], cwd=root, env=env, capture_output=True, text=True, timeout=120
    )


def _copy(tmp_path: Path) -> Path:
    root = tmp_path / "repo"
    shutil.copytree(PKG, root / "sepmj", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(ROOT / "pyproject.toml", root / "pyproject.toml")
    return root


def test_contracts_hold_on_the_package():
    r = _lint(ROOT)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "broken" in r.stdout and "0 broken" in r.stdout


@pytest.mark.parametrize(
    ("module", "line", "contract"),
    [
        # a back edge: a physics kernel importing the statistics layer
        ("physics/gravity.py", "from sepmj.uq import stats", "One-way layers"),
        # a back edge written as a lazy import inside a function
        ("sim/model.py", "def _late():\n    from sepmj.cli import main\n", "One-way layers"),
        # statistics drawing
        ("uq/stats.py", "import matplotlib.pyplot", "never draw or record"),
    ],
)
def test_an_added_back_edge_breaks_the_contract(tmp_path, module, line, contract):
    root = _copy(tmp_path)
    assert _lint(root).returncode == 0  # the copy itself is clean
    f = root / "sepmj" / module
    f.write_text(f.read_text() + "\n\n" + line + "\n")
    r = _lint(root)
    assert r.returncode != 0
    assert contract in r.stdout and "BROKEN" in r.stdout, r.stdout


def import_graph(pkg_dir: Path, name: str = "sepmj") -> dict[str, set[str]]:
    """Module -> the package's modules it imports (anywhere in its body)."""
    mods = {}
    for p in pkg_dir.rglob("*.py"):
        parts = p.relative_to(pkg_dir.parent).with_suffix("").parts
        mods[".".join(parts).removesuffix(".__init__")] = p
    graph: dict[str, set[str]] = {m: set() for m in mods}
    for m, p in mods.items():
        pkg = m if p.name == "__init__.py" else m.rsplit(".", 1)[0]
        for node in ast.walk(ast.parse(p.read_text())):
            names: list[str] = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    up = pkg.split(".")[: len(pkg.split(".")) - node.level + 1]
                    base = ".".join(up + ([base] if base else []))
                names = [base] + [f"{base}.{a.name}" for a in node.names]
            graph[m].update(n for n in names if n in mods and n != m and n != name)
    return graph


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_no_import_circles():
    graph = import_graph(PKG)
    assert len(graph) > 40  # the walk saw the whole package
    assert circles(graph) == []


def test_the_circle_finder_finds_a_circle(tmp_path):
    root = _copy(tmp_path)
    # errors is imported by scenario; a lazy import back closes a circle
    f = root / "sepmj" / "core" / "errors.py"
    f.write_text(f.read_text() + "\n\ndef _late():\n    from sepmj.core.scenario import load\n")
    found = circles(import_graph(root / "sepmj"))
    assert any({"sepmj.core.errors", "sepmj.core.scenario"} <= set(c) for c in found), found


def _fresh_python_prints(code: str) -> str:
    """What code prints in a fresh interpreter (which has imported nothing yet)."""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    return r.stdout.strip()


def test_the_command_line_loads_without_mujoco():
    """MuJoCo binds its OpenGL backend when imported, and `sepmj render` picks
    that backend after parsing: building the parser must not import MuJoCo."""
    code = "import sys, sepmj.cli.main as m; m.build_parser(); print('mujoco' in sys.modules)"
    assert _fresh_python_prints(code) == "False"


def test_a_monte_carlo_worker_starts_without_scipy_stats():
    """A worker imports what a chunk needs (`sepmj.uq.mc`), and for normal and
    uniform laws that is not scipy.stats, over a second of every worker's start."""
    code = "import sys, sepmj.uq.mc; print('scipy.stats' in sys.modules)"
    assert _fresh_python_prints(code) == "False"
