"""The first run on a cold numba cache says that it compiles; a warm one says nothing (#36)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from sepmj.sim.jitnotice import ENV

NOTICE = "sepmj: compiling the engine's kernels once"

# One small kernel of sepmj's own, through the notice as the engines install it.
_ONE_KERNEL = """
import numpy as np
from sepmj.sim import jitnotice
jitnotice.install()
jitnotice.install()  # twice: still one listener, one notice
from sepmj.physics.gravity import gravity_accel
gravity_accel(np.zeros((2, 3)))
"""


def _run(argv: list[str], cache: Path, cwd: Path, notice: str | None = None):
    env = {k: v for k, v in os.environ.items() if k != ENV}
    env["NUMBA_CACHE_DIR"] = str(cache)
    if notice is not None:
        env[ENV] = notice
    return subprocess.run(argv, env=env, cwd=cwd, capture_output=True, text=True, timeout=900)


def test_notice_on_a_cold_cache_and_silence_on_a_warm_one(tmp_path):
    cache = tmp_path / "numba"
    cold = _run([sys.executable, "-c", _ONE_KERNEL], cache, tmp_path)
    assert cold.returncode == 0, cold.stderr
    assert cold.stderr.count(NOTICE) == 1, cold.stderr
    assert str(cache) in cold.stderr  # where the cache is
    assert "sepmj:   compiled physics.gravity._fill" in cold.stderr
    assert "1 kernels" in cold.stderr

    warm = _run([sys.executable, "-c", _ONE_KERNEL], cache, tmp_path)
    assert warm.returncode == 0, warm.stderr
    assert warm.stderr == ""


def test_compile_notice_0_silences_it(tmp_path):
    out = _run([sys.executable, "-c", _ONE_KERNEL], tmp_path / "numba", tmp_path, notice="0")
    assert out.returncode == 0, out.stderr
    assert out.stderr == ""


def test_a_kernel_outside_sepmj_is_not_announced(tmp_path):
    code = (
        "import numba\nfrom sepmj.sim import jitnotice\njitnotice.install()\n"
        "f = numba.njit(lambda x: x + 1)\nassert f(1) == 2\n"
    )
    out = _run([sys.executable, "-c", code], tmp_path / "numba", tmp_path)
    assert out.returncode == 0, out.stderr
    assert out.stderr == ""


def test_quiet_commands_silence_the_notice(monkeypatch):
    """--quiet promises nothing on stderr but errors: the command line sets
    SEPMJ_COMPILE_NOTICE=0 before the command runs (and its workers start)."""
    from sepmj.cli import main, simulate

    seen = []
    monkeypatch.setenv(ENV, "1")
    monkeypatch.setattr(simulate, "run", lambda args: seen.append(os.environ[ENV]) or 0)
    assert main.main(["simulate", "single"]) == 0
    assert main.main(["simulate", "single", "--quiet"]) == 0
    assert seen == ["1", "0"]


@pytest.mark.slow
def test_first_simulate_says_it_compiles_then_runs_silently(tmp_path):
    """The whole first run of a cold install (a minute or so), then a warm one."""
    cache = tmp_path / "numba"
    argv = [sys.executable, "-m", "sepmj", "simulate", "single", "--out", "out"]
    cold = _run(argv, cache, tmp_path)
    assert cold.returncode == 0, cold.stderr
    assert cold.stderr.startswith(NOTICE), cold.stderr
    assert cold.stderr.count("sepmj:   compiled ") >= 3, cold.stderr

    warm = _run(argv, cache, tmp_path)
    assert warm.returncode == 0, warm.stderr
    assert NOTICE not in warm.stderr and "compiled" not in warm.stderr, warm.stderr
