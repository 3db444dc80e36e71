"""The API's campaigns from a plain script, `python -c` and a notebook-like
`__main__`, with no `if __name__ == "__main__":` guard (issue #30, point 6).

Worker processes must not re-run the caller's main module (they did, and the
pool broke: BrokenProcessPool), and their results are bit-identical to a run in
this process. A failed campaign in a temporary directory never advises
resuming that directory, which is gone.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import sepmj
from sepmj.core.errors import SepmjError

ROOT = Path(__file__).resolve().parents[1]
RUNS, CHUNK, SEED = 4, 2, 7  # two chunks: both workers of the pool get one

# What the unguarded caller runs: a two-worker Monte Carlo and a FOSM, saved.
CAMPAIGN = textwrap.dedent(
    f"""
    import sys
    import numpy as np
    import sepmj
    r = sepmj.monte_carlo("paper", runs={RUNS}, chunk_size={CHUNK}, seed={SEED}, threads=2)
    f = sepmj.fosm("paper", threads=2)
    np.savez(sys.argv[1], fosm_std=f.table["std"], **r.samples)
    print("campaign done")
    """
)


def _env() -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")])
    return env


@pytest.fixture(scope="module")
def in_process() -> dict:
    r = sepmj.monte_carlo("paper", runs=RUNS, chunk_size=CHUNK, seed=SEED, threads=1)
    return {"fosm_std": sepmj.fosm("paper", threads=1).table["std"], **r.samples}


def _check(proc: subprocess.CompletedProcess, npz: Path, expected: dict) -> None:
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert proc.stdout.count("campaign done") == 1  # the caller ran once, not per worker
    with np.load(npz) as z:
        got = {k: z[k] for k in z.files}
    assert sorted(got) == sorted(expected)
    for k, v in expected.items():
        same = got[k].dtype == v.dtype and got[k].tobytes() == np.asarray(v).tobytes()
        assert same and got[k].shape == v.shape, k  # bit for bit


def test_plain_script_without_guard(tmp_path: Path, in_process: dict) -> None:
    script = tmp_path / "campaign.py"
    script.write_text(CAMPAIGN)
    npz = tmp_path / "out.npz"
    proc = subprocess.run(
        [sys.executable, str(script), str(npz)],
        capture_output=True, text=True, cwd=tmp_path, env=_env(), timeout=600,
    )  # fmt: skip
    _check(proc, npz, in_process)


def test_python_c_without_guard(tmp_path: Path, in_process: dict) -> None:
    npz = tmp_path / "out.npz"
    proc = subprocess.run(
        [sys.executable, "-c", CAMPAIGN, str(npz)],
        capture_output=True, text=True, cwd=tmp_path, env=_env(), timeout=600,
    )  # fmt: skip
    _check(proc, npz, in_process)


def test_module_main_without_guard(tmp_path: Path, in_process: dict) -> None:
    """`python -m campaign`: the main module has a name, which spawn re-imported too."""
    (tmp_path / "campaign.py").write_text(CAMPAIGN)
    npz = tmp_path / "out.npz"
    proc = subprocess.run(
        [sys.executable, "-m", "campaign", str(npz)],
        capture_output=True, text=True, cwd=tmp_path, env=_env(), timeout=600,
    )  # fmt: skip
    _check(proc, npz, in_process)


def test_failed_temporary_campaign_names_no_missing_folder(monkeypatch) -> None:
    from sepmj.uq import mc

    made: list[str] = []
    real_mkdtemp = sepmj.api.studies.tempfile.mkdtemp

    def mkdtemp(**kw):
        made.append(real_mkdtemp(**kw))
        return made[-1]

    def broken(*a, **kw):
        raise RuntimeError("a chunk that fails")

    monkeypatch.setattr(sepmj.api.studies.tempfile, "mkdtemp", mkdtemp)
    monkeypatch.setattr(mc, "chunk_task", broken)
    with pytest.raises(SepmjError) as e:
        sepmj.monte_carlo("paper", runs=2, chunk_size=2, threads=1)
    msg = str(e.value)
    assert "a chunk that fails" in msg
    assert not Path(made[0]).exists()  # the temporary directory is removed...
    assert made[0] not in msg.split("failed in its worker")[1]  # ...and not offered
    assert "--resume DIR" in msg and "out=DIR" in msg
