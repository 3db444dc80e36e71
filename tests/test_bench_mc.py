"""tools/bench_mc.py: the floor does MuJoCo's work of the campaign, and the
chunk split is taken without changing the run."""

from __future__ import annotations

import numpy as np
import pytest

from sepmj.core import scenario
from sepmj.sim import engine
from sepmj.uq import uncertainty
from tests.conftest import load_tool

N = 6


@pytest.fixture(scope="module")
def bench():
    return load_tool("bench_mc")


def _floor_loads(bench, monkeypatch, loaded: bool) -> tuple[list[np.ndarray], int]:
    """Per step of the floor's chunk, the bodies whose xfrc_applied is non-zero in
    every world, (nbody,) bool; and the ejection step."""
    seen = []

    class Recording(bench.BatchSim):
        def step(self, ids):
            seen.append(np.any(self.xfrc_applied != 0.0, axis=2).all(axis=0))
            return super().step(ids)

    monkeypatch.setattr(bench, "BatchSim", Recording)
    sc = scenario.load(None, [])
    nsteps, _, k_eject = bench.schedule(sc)
    params, corr = uncertainty.resolve(sc), uncertainty.correlation_matrix(sc)
    x = uncertainty.sample(params, corr, sc.uncertainty.seed, np.arange(N))
    eng = engine.Engine(sc, N, {q.path: x[:, k] for k, q in enumerate(params)})
    assert bench._floor_chunk(eng, 1, 30.0, 20.0, loaded) > 0
    assert len(seen) == nsteps
    return seen, k_eject


def test_the_loaded_floor_applies_xfrc_where_the_engine_does(bench, monkeypatch):
    """The stages from the first step, the parachute from bag ejection, in every
    world; the all-zero floor nowhere."""
    v = engine.Engine(scenario.load(None, []), 1).vehicle
    ib, ip, ic = v.body["booster"], v.body["payload"], v.body["chute"]
    seen, k_eject = _floor_loads(bench, monkeypatch, True)
    assert all(s[ib] and s[ip] for s in seen)
    assert not any(s[ic] for s in seen[:k_eject])
    assert all(s[ic] for s in seen[k_eject:])
    assert not seen[0][0]  # the world body
    zero, _ = _floor_loads(bench, monkeypatch, False)
    assert not any(s.any() for s in zero)


def test_the_chunk_split_names_each_part_and_leaves_the_run_unchanged(bench):
    sc = scenario.load(None, [])
    params, corr = uncertainty.resolve(sc), uncertainty.correlation_matrix(sc)
    x = uncertainty.sample(params, corr, sc.uncertainty.seed, np.arange(N))
    ov = {q.path: x[:, k] for k, q in enumerate(params)}
    r, parts = bench._profiled(engine.Engine(sc, N, ov, nthread=1))
    assert set(parts) == {"step", "force_pass", "kinematics", "rest"}
    for name in ("step", "force_pass", "kinematics"):
        assert parts[name] > 0, name  # each name matched cProfile's entry
    assert parts["rest"] >= 0
    plain = engine.Engine(sc, N, ov, nthread=1).run()
    np.testing.assert_array_equal(r.d_rel_m, plain.d_rel_m)
    assert r.sensor_world_steps == plain.sensor_world_steps
