"""The import budget of start-up: `import sepmj` and parsing any command's
arguments load none of the heavy modules (issue #36). Speed itself is measured
by tools/bench_startup.py, never by a timed test."""

from __future__ import annotations

import argparse
import json
import subprocess
import sys

import pytest

# The modules that cost start-up its seconds: numba and its kernels, the
# figures, the recordings, the cluster, the reliability library, the engine.
HEAVY = ("numba", "matplotlib", "rerun", "dask", "distributed", "openturns", "mujoco", "scipy")

# Run in a fresh interpreter: the test process has imported everything already.
_PROBE = """
import contextlib, io, json, sys
HEAVY = set(json.loads(sys.argv[1]))

def heavy():
    return sorted({m.split(".")[0] for m in sys.modules} & HEAVY)

found = {}
import sepmj
found["import sepmj"] = heavy()
from sepmj.cli.main import build_parser
parser = build_parser()
found["build_parser()"] = heavy()
sub = next(a for a in parser._actions if a.choices and a.dest == "command")
found["commands"] = sorted(sub.choices)
for argv in [["--help"], *([c, "--help"] for c in sorted(sub.choices))]:
    with contextlib.redirect_stdout(io.StringIO()), contextlib.suppress(SystemExit):
        build_parser().parse_args(argv)
    found["sepmj " + " ".join(argv)] = heavy()
print(json.dumps(found))
"""


def _probe() -> dict:
    out = subprocess.run(
        [sys.executable, "-c", _PROBE, json.dumps(HEAVY)],
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(out.stdout)


@pytest.fixture(scope="module")
def probe() -> dict:
    return _probe()


def test_import_sepmj_loads_no_heavy_module(probe):
    assert probe["import sepmj"] == []


def test_parsing_any_command_loads_no_heavy_module(probe):
    assert len(probe["commands"]) >= 10  # every command was parsed, not none
    loaded = {step: mods for step, mods in probe.items() if step != "commands" and mods}
    assert loaded == {}, f"heavy modules loaded at parse time: {loaded}"


def test_module_help_loads_no_heavy_module():
    """`python -m sepmj COMMAND --help`, as a user types it: exit 0, the usage
    printed, and none of HEAVY in sys.modules when the interpreter exits."""
    code = (
        "import atexit, json, sys\n"
        f"HEAVY = set({list(HEAVY)!r})\n"
        "atexit.register(lambda: print('LOADED', json.dumps(sorted("
        "{m.split('.')[0] for m in sys.modules} & HEAVY)), file=sys.stderr))\n"
        "import runpy; sys.argv = ['sepmj', 'mc', '--help']\n"
        "runpy.run_module('sepmj', run_name='__main__')\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert "usage: sepmj mc" in out.stdout
    assert "LOADED []" in out.stderr, out.stderr


def test_live_args_are_reruns_script_args():
    """views.liveargs writes Rerun's `rr.script_add_args` out (so that parsing
    needs no rerun): both must add the same options, or an upgrade of rerun-sdk
    changed them and liveargs must follow."""
    rr = pytest.importorskip("rerun")
    from sepmj.views.liveargs import script_add_args

    def options(add) -> list[tuple]:
        p = argparse.ArgumentParser(add_help=False)
        add(p)
        return [
            (a.option_strings, a.dest, a.nargs, a.const, a.default, a.type, a.help)
            for a in p._actions
        ]

    assert options(script_add_args) == options(rr.script_add_args)


def test_lazy_api_names_are_the_modules_own():
    """sepmj.api loads its modules on first use; every name of __all__ still
    resolves, to the object its module defines."""
    import importlib

    import sepmj
    import sepmj.api as api

    for name in api.__all__:
        obj = getattr(api, name)
        assert obj is getattr(importlib.import_module(api._NAMES[name]), name)
    for name in sepmj.__all__:
        assert getattr(sepmj, name) is not None
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        api.nope  # noqa: B018
