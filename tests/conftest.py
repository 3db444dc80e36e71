"""Shared helpers: scenario variants of the packaged paper case, and the tools."""

from __future__ import annotations

import importlib.util
import os
import sys
from pathlib import Path

import pytest

from sepmj.core import scenario

# No compile notice (sim/jitnotice.py) in the tests' stderr, in process or in the
# commands they start: on a cold numba cache the first test to compile would
# see it where it checks stderr. tests/test_jitnotice.py turns it back on.
os.environ["SEPMJ_COMPILE_NOTICE"] = "0"

VACUUM = [
    "environment.atmosphere=false",
    "environment.gravity=false",
    "environment.earth_rotation=false",
    "environment.wind=false",
    "thrust.level_n=0.0",
]


def load_tool(name: str):
    """The module tools/NAME.py (tools are scripts, not a package).

    It is registered in sys.modules while it runs, as an import would: a dataclass
    looks its module up there.
    """
    path = Path(__file__).resolve().parents[1] / "tools" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


def variant(*sets: str):
    """The paper case with --set style overrides applied."""
    return scenario.load(None, list(sets))


@pytest.fixture(scope="session", autouse=True)
def quiet_mujoco():
    """Tests make worlds diverge on purpose: keep MuJoCo's warnings off the
    console and out of a MUJOCO_LOG.TXT in the working directory, as the CLI does."""
    from sepmj.sim.mjlog import quiet_mujoco

    quiet_mujoco()


@pytest.fixture(scope="session")
def paper():
    return scenario.load()


_CALLS = r"""
import contextlib, io, json, sys, traceback
from sepmj.cli.main import main
results = []
for argv in json.load(sys.stdin):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            rc = main(argv)
        except SystemExit as e:
            rc = e.code
        except Exception:
            traceback.print_exc()
            rc = 1
    rc = 0 if rc is None else rc if isinstance(rc, int) else 1
    results.append([rc, out.getvalue(), err.getvalue()])
sys.stdout.write(json.dumps(results))
"""


def sepmj_calls(argvs: list[list[str]], env: dict | None = None, timeout: float = 600):
    """`sepmj ARGV` for each ARGV, one after another in ONE fresh interpreter (for
    commands that must bind OpenGL before MuJoCo is imported, which this process
    did without): [(exit status, stdout, stderr)] as `python -m sepmj` gives them,
    its `main` run once per call. Saves an interpreter start per call."""
    import json
    import subprocess

    r = subprocess.run(
        [sys.executable, "-c", _CALLS],
        input=json.dumps(argvs),
        capture_output=True,
        text=True,
        timeout=timeout,
        env=env,
    )
    assert r.returncode == 0, r.stderr
    return [tuple(x) for x in json.loads(r.stdout)]
