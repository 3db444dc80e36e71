"""Collision and the clearance sensor run only where they can matter.

The gated run must equal one with collision (and the constraint pipeline) on in
every world at every step, bit for bit, and its clearance minima must equal
those of a run that reads the sensor at every step (a traced run).
"""

from __future__ import annotations

import numpy as np
import pytest

from sepmj.core import scenario
from sepmj.sim import engine
from sepmj.uq import uncertainty

N = 6


def _worlds():
    sc = scenario.load()
    params = uncertainty.resolve(sc)
    # the +-3 sigma corners of the spring force, the nominal, and three samples
    x = np.concatenate(
        [
            uncertainty.fosm_points(params, h=3.0)[[0, 7, 8]],
            uncertainty.sample(params, uncertainty.correlation_matrix(sc), 7, np.arange(3)),
        ]
    )
    return sc, {q.path: x[:, k] for k, q in enumerate(params)}


FIELDS = (
    "d_rel_m",
    "rel_pos_m",
    "min_clearance_m",
    "min_clearance_time_s",
    "min_clearance_after_stroke_m",
    "recontact",
    "stroke_end_s",
    "line_stretch_s",
    "d_rel_grid_m",
    "failed",
)


@pytest.fixture(scope="module")
def runs():
    sc, ov = _worlds()
    gated = engine.Engine(sc, N, ov, nthread=1).run()
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(engine, "CONTACT_GATE_SLACK_M", np.inf)
        always = engine.Engine(sc, N, ov, nthread=1).run()
    traced = engine.Engine(sc, N, ov, nthread=1).run(trace=True)
    return sc, gated, always, traced


def test_collision_gating_changes_no_bit(runs):
    sc, gated, always, _ = runs
    nsteps = round(sc.analysis.end_after_release_s / sc.integration.timestep_s)
    assert always.contact_world_steps == N * (nsteps + 1)
    # it does gate: collision ran while clamped and in the stroke, and little after
    assert 0 < gated.contact_world_steps < 0.1 * always.contact_world_steps
    for f in FIELDS:
        np.testing.assert_array_equal(getattr(gated, f), getattr(always, f), err_msg=f)


def test_gated_clearance_minima_equal_every_step_sensing(runs):
    _, gated, _, traced = runs
    assert traced.sensor_world_steps > 10 * gated.sensor_world_steps
    for f in ("min_clearance_m", "min_clearance_time_s", "min_clearance_after_stroke_m"):
        np.testing.assert_array_equal(getattr(gated, f), getattr(traced, f), err_msg=f)
    np.testing.assert_array_equal(gated.d_rel_m, traced.d_rel_m)
