"""Failures: diverging worlds, and interrupted checkpoint writes.

MuJoCo's batch and its one-MjData loop do not report the same warnings for a
world whose accelerations blow up (the loop's mj_step warns BADQACC; the batch
surfaced nothing until the state was NaN, eight steps later). The engine's own
screen (|qpos|, |qvel|, |qacc| within screen.MAX_STATE, MuJoCo's mjMAXVAL) makes
the failure path-independent; the healthy worlds beside it stay bit-identical.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sepmj.sim import engine, screen
from tests.conftest import variant

SHORT = ["analysis.end_after_release_s=0.6", "analysis.times_after_release_s=[0.3, 0.6]"]


def test_divergence_is_caught_identically_on_batch_and_loop() -> None:
    sc = variant(*SHORT)
    # 1e13 N/m: semi-implicit Euler at 2 ms is violently unstable; 1e9 is stiff but stable
    k = np.array([20000.0, 1e13, 20000.0, 1e9])
    batch = engine.Engine(sc, 4, {"spring.stiffness_n_m": k}, nthread=1).run()
    loop = engine.Engine(sc, 4, {"spring.stiffness_n_m": k}, nthread=1).run(reference=True)
    assert batch.failed.tolist() == [False, True, False, False]
    assert batch.failed.tolist() == loop.failed.tolist()
    assert batch.fail_reason == loop.fail_reason
    assert batch.fail_reason[1] == screen.FAIL_NONFINITE
    np.testing.assert_array_equal(batch.fail_time_s, loop.fail_time_s)
    # caught within a few steps of the blow-up, not when it reaches NaN
    assert batch.fail_time_s[1] <= sc.clamp.release_time_s + 5 * sc.integration.timestep_s
    good = ~batch.failed
    np.testing.assert_array_equal(batch.d_rel_m[good], loop.d_rel_m[good])
    np.testing.assert_array_equal(batch.min_clearance_m[good], loop.min_clearance_m[good])
    assert np.isnan(batch.d_rel_m[1]).all()


def test_interrupted_atomic_write_leaves_no_file(tmp_path, monkeypatch) -> None:
    """Ctrl-C inside a checkpoint write: no partial chunk, no stray temp file."""
    from sepmj.core import files

    def interrupted(path, **arrays):
        Path(path).write_bytes(b"PK\x03\x04 half a zip")
        raise KeyboardInterrupt

    monkeypatch.setattr(np, "savez", interrupted)  # files imports numpy when it writes
    target = tmp_path / "00000000-00000004.npz"
    with pytest.raises(KeyboardInterrupt):
        files.atomic_savez(target, index=np.arange(4))
    assert list(tmp_path.iterdir()) == []
    monkeypatch.undo()
    files.atomic_savez(target, index=np.arange(4))
    assert [p.name for p in tmp_path.iterdir()] == [target.name]
