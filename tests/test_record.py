"""Tests for sepmj.views.record: the .rrd file verifies, reads back, and holds the trace."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import mujoco
import numpy as np
import pytest
import rerun as rr
import rerun.blueprint as rrb

from sepmj.core import scenario
from sepmj.sim import engine
from sepmj.views import record, record_blueprint
from tests.rrd_helpers import assert_verifies, recording_names, series
from tests.rrd_helpers import chunks as read_chunks

SHORT = ["analysis.end_after_release_s=1.0", "analysis.times_after_release_s=[0.6, 1.0]"]

EXPECTED_ENTITIES = (
    "world/booster",
    "world/payload",
    "world/chute",
    "world/riser",
    "world/trajectory/booster",
    "world/trajectory/payload",
    "world/booster/geom/booster_visual",
    "world/payload/geom/payload_visual",
    "world/payload/geom/payload_dome_visual",
    "world/booster/collision/booster_body",
    "plots/d_rel/d_rel",
    "plots/d_rel/safe_distance",
    "plots/clearance",
    "plots/mach/booster",
    "plots/mach/payload",
    "plots/q/booster",
    "plots/q/payload",
    "plots/spring_force",
    "plots/riser_tension",
    "plots/drag/booster",
    "plots/drag/payload",
    "plots/drag/chute",
    "plots/thrust",
    "plots/alpha/booster",
    "plots/alpha/payload",
    "plots/chute_cd_s",
    "world/payload/relative/booster",
    "world/booster/relative/payload",
    "events",
)


@pytest.fixture(scope="module")
def run():
    """The short paper run, traced: (scenario, engine, result)."""
    sc = scenario.load(None, SHORT)
    eng = engine.Engine(sc, 1)
    return sc, eng, eng.run(trace=True)


@pytest.fixture(scope="module")
def rrd(run, tmp_path_factory) -> Path:
    sc, eng, res = run
    path = tmp_path_factory.mktemp("rrd") / "run.rrd"
    out = record.write_recording(path, res, eng.vehicle, sc)
    assert out == path
    return path


def test_file_is_written_and_closed(rrd):
    assert rrd.is_file() and rrd.stat().st_size > 0


def test_rrd_verify(rrd):
    assert_verifies(rrd)


def test_entities_present(rrd):
    chunks = read_chunks(rrd)
    missing = [e for e in EXPECTED_ENTITIES if e not in chunks]
    assert not missing, f"missing entities: {missing}; found {sorted(chunks)}"


def test_blueprint_stored(rrd):
    assert len(rr.chunk.RrdReader(rrd).blueprints()) == 1


def test_d_rel_series_matches_trace(run, rrd):
    _, _, res = run
    tr = res.trace.arrays()
    t, vals = series(read_chunks(rrd)["plots/d_rel/d_rel"], "Scalars:scalars")
    assert len(vals) == len(tr["t_s"])
    np.testing.assert_allclose(t, tr["t_s"], rtol=0, atol=1e-9)
    # Scalars are float64 in Rerun: the trace values come back exactly.
    np.testing.assert_array_equal(np.array([v[0] for v in vals]), tr["d_rel"][:, 0])


def test_transforms_match_trace(run, rrd):
    _, _, res = run
    tr = res.trace.arrays()
    chunks = read_chunks(rrd)
    (origin,) = [
        np.ravel(rb.column("origin_m").to_pylist())
        for rb in (c.to_record_batch() for c in chunks["world"])
        if "origin_m" in rb.schema.names
    ]
    np.testing.assert_array_equal(origin, tr["booster_pos"][0, 0])
    _, trans = series(chunks["world/payload"], "Transform3D:translation")
    _, quat = series(chunks["world/payload"], "Transform3D:quaternion")
    trans = np.array([v[0] for v in trans])
    quat = np.array([v[0] for v in quat])
    assert trans.shape == (len(tr["t_s"]), 3)
    # positions are relative to the booster CG at the first sample (float32 in Rerun)
    expected = tr["payload_pos"][:, 0] - origin
    np.testing.assert_allclose(trans, expected, rtol=1e-6, atol=1e-3)
    q = tr["payload_quat"][:, 0]
    np.testing.assert_allclose(quat, np.concatenate([q[:, 1:], q[:, :1]], axis=1), atol=1e-6)


def test_safe_distance_line(run, rrd):
    sc, _, _ = run
    _, vals = series(read_chunks(rrd)["plots/d_rel/safe_distance"], "Scalars:scalars")
    assert [v[0] for v in vals] == [sc.analysis.safe_distance_m] * 2


def test_events(run, rrd):
    _, _, res = run
    t, text = series(read_chunks(rrd)["events"], "TextLog:text")
    text = [v[0] for v in text]
    assert text[0] == "clamp release" and t[0] == pytest.approx(0.0)
    assert any(s.startswith("bag ejection") for s in text)
    assert any(s.startswith("line stretch") for s in text)
    k = next(i for i, s in enumerate(text) if s.startswith("line stretch"))
    # sampled at the trace interval: within one sample of the engine's line stretch
    assert abs(t[k] - res.line_stretch_s[0]) <= 0.005 + 1e-9
    assert np.all(np.diff(t) >= 0)


def test_no_trace_rejected(run, tmp_path):
    sc, eng, res = run
    with pytest.raises(ValueError, match="trace"):
        record.write_recording(
            tmp_path / "x.rrd", dataclasses.replace(res, trace=None), eng.vehicle, sc
        )
    with pytest.raises(ValueError, match="world"):
        record.write_recording(tmp_path / "x.rrd", res, eng.vehicle, sc, world=1)


def test_relative_paths_in_body_frames(run, rrd):
    _, _, res = run
    tr = res.trace.arrays()
    (strips,) = _static_rows(read_chunks(rrd)["world/payload/relative/booster"])
    rel = np.array(strips[0])
    # the last point: the booster CG seen from the payload's body frame
    q = tr["payload_quat"][-1, 0]
    d = tr["booster_pos"][-1, 0] - tr["payload_pos"][-1, 0]
    rot = np.zeros((3, 3))
    mujoco.mju_quat2Mat(rot.ravel(), q)
    np.testing.assert_allclose(rel[-1], rot.T @ d, rtol=1e-5, atol=1e-3)
    assert len(rel) == len(range(0, len(tr["t_s"]), record.RELATIVE_STRIDE)) + (
        (len(tr["t_s"]) - 1) % record.RELATIVE_STRIDE != 0
    )


def _static_rows(chunk_list):
    return [
        rb.column("LineStrips3D:strips").to_pylist()[0]
        for rb in (c.to_record_batch() for c in chunk_list if c.is_static)
        if "LineStrips3D:strips" in rb.schema.names
    ]


def test_recording_name(rrd):
    names = recording_names(rrd)
    assert "separation: paper" in names, names


def test_default_blueprint():
    bp = record.default_blueprint()
    assert isinstance(bp, rrb.Blueprint)
    eye = record_blueprint.eye_for(np.array([[0.0, 0.0, 0.0], [10.0, 0.0, 0.0]]), 1.0)
    assert eye.look_target == (5.0, 0.0, 0.0)
    assert isinstance(record.default_blueprint(eyes={"payload": eye}, video=True), rrb.Blueprint)


def test_every_series_has_a_panel():
    shown = {p for view in record_blueprint.plot_grid().contents for p in view.contents}
    assert set(record.SERIES) | {record_blueprint.SAFE_PATH} == shown
