"""Tests for the views of any number of bodies: recording, figures, video.

Each test builds its vehicle here: an MJCF of freejoint bodies (a cylinder and
a box each, visual and collision) and a 3-slide point mass, with a synthetic
trajectory on which they separate. Nothing here runs the engine.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest
import rerun as rr

from sepmj.views import vehicle, vehicle_plots, vehicle_record
from tests.rrd_helpers import assert_verifies, recording_names, series
from tests.rrd_helpers import chunks as read_chunks

SAFE_M = 3.0
T_END_S = 1.0
N_T = 51
NOSE_VERTICES = "0 -0.3 -0.3  0 0.3 -0.3  0 0 0.35  0.6 0 0"  # a tetrahedron, mesh frame


def mjcf(n_rigid: int, point_mass: bool = True) -> str:
    """n_rigid freejoint bodies "stage_<i>" and, optionally, a point mass "chute"."""
    bodies = []
    for i in range(n_rigid):
        rgba = " ".join(f"{c / 255:.3f}" for c in vehicle.rgb(i)) + " 1"
        bodies.append(
            f"""
            <body name="stage_{i}" pos="{2.0 * i} 0 0">
              <freejoint/>
              <inertial pos="0 0 0" mass="100" diaginertia="10 30 30"/>
              <geom name="stage_{i}_body" type="cylinder" size="0.4 0.8" euler="0 90 0"
                    group="2" rgba="{rgba}" contype="0" conaffinity="0"/>
              <geom name="stage_{i}_box" type="box" size="0.2 0.5 0.5" pos="-0.6 0 0"
                    group="2" rgba="{rgba}" contype="0" conaffinity="0"/>
              <geom name="stage_{i}_nose" type="mesh" mesh="nose" pos="0.8 0 0"
                    group="2" rgba="{rgba}" contype="0" conaffinity="0"/>
              <geom name="stage_{i}_strut" type="capsule" size="0.05 0.3" pos="0 0.45 0"
                    euler="0 90 0" group="2" contype="0" conaffinity="0"/>
              <geom name="stage_{i}_hull" type="cylinder" size="0.4 0.8" euler="0 90 0"
                    group="3" contype="1" conaffinity="1"/>
              <geom name="stage_{i}_fin" type="box" size="0.3 0.6 0.02" pos="-0.6 0 0"
                    group="3" contype="1" conaffinity="1"/>
            </body>"""
        )
    if point_mass:
        bodies.append(
            """
            <body name="chute" pos="-1.6 0 0">
              <joint name="chute_x" type="slide" axis="1 0 0"/>
              <joint name="chute_y" type="slide" axis="0 1 0"/>
              <joint name="chute_z" type="slide" axis="0 0 1"/>
              <inertial pos="0 0 0" mass="5" diaginertia="0.1 0.1 0.1"/>
              <geom name="chute_bag" type="sphere" size="0.5" group="2" rgba="1 0.8 0.1 1"
                    contype="0" conaffinity="0"/>
              <geom name="chute_hit" type="sphere" size="0.5" group="3" contype="1"
                    conaffinity="1"/>
            </body>"""
        )
    return (
        f'<mujoco><asset><mesh name="nose" vertex="{NOSE_VERTICES}"/></asset>'
        f"<worldbody>{''.join(bodies)}</worldbody></mujoco>"
    )


def yaw_quat(angle: np.ndarray) -> np.ndarray:
    """(T, 4) w-first quaternions of a rotation by angle (T,) rad about z."""
    return np.stack([np.cos(angle / 2), 0 * angle, 0 * angle, np.sin(angle / 2)], axis=1)


def vehicle_case(n_rigid: int, point_mass: bool = True, n_t: int = N_T):
    """(model, bodies, pairs, trace, events): the bodies fly downrange at 300 m/s
    and drift apart, body i sideways and up at i m/s, turning slowly."""
    model = mujoco.MjModel.from_xml_string(mjcf(n_rigid, point_mass))
    bodies = tuple(f"stage_{i}" for i in range(n_rigid)) + (("chute",) if point_mass else ())
    n_b = len(bodies)
    t = np.linspace(0.0, T_END_S, n_t)
    start = np.array([[2.0 * i, 0.0, 0.0] for i in range(n_rigid)] + [[-1.6, 0, 0]] * point_mass)
    base = np.array([1000.0, 50.0, 20000.0])  # far from the launch site: float32 matters
    drift = np.array([[0.0, 1.5 * i, 1.0 * i] for i in range(n_b)])
    drift[:, 0] = 2.0 * np.arange(n_b)  # and downrange apart
    pos = (
        base
        + start[None]
        + 300.0 * t[:, None, None] * np.array([1.0, 0, 0])
        + ((t**2)[:, None, None] * drift[None])
    )
    quat = np.stack(
        [yaw_quat(0.2 * i * t) if b != "chute" else yaw_quat(0 * t) for i, b in enumerate(bodies)],
        axis=1,
    )
    pairs = tuple(
        (f"{bodies[0]}-{b}", bodies[0], b) for b in bodies[1:]
    )  # the first body against every other
    idx = {b: i for i, b in enumerate(bodies)}
    d_rel = np.zeros((n_t, len(pairs)))
    for j, (_, a, b) in enumerate(pairs):
        d_rel[:, j] = np.linalg.norm(pos[:, idx[a]] - pos[:, idx[b]], axis=1)
    clearance = d_rel - 1.6
    clearance[-1, :1] = np.inf  # far apart: the clearance may be infinite
    trace = {
        "t_s": t,
        "pos_m": pos,
        "quat_wxyz": quat,
        "d_rel_m": d_rel,
        "clearance_m": clearance,
        "mach": np.full((n_t, n_b), 0.9) + 0.01 * np.arange(n_b),
    }
    events = [(0.0, "weld clamp released"), (0.12, "hinge left released")]
    return model, bodies, pairs, trace, events


@pytest.fixture(scope="module", params=[(2, True), (4, True)], ids=["3 bodies", "5 bodies"])
def case(request):
    return vehicle_case(*request.param)


@pytest.fixture(scope="module")
def rrd(case, tmp_path_factory) -> Path:
    model, bodies, pairs, trace, events = case
    path = tmp_path_factory.mktemp("vrrd") / "vehicle.rrd"
    out = vehicle_record.write_vehicle_recording(
        path, model, bodies, pairs, trace, events, title="separation: test", safe_distance_m=SAFE_M
    )
    assert out == path and path.is_file()
    return path


# ------------------------------------------------------------------ recording
def test_rrd_verifies(rrd):
    assert_verifies(rrd)
    assert len(rr.chunk.RrdReader(rrd).blueprints()) == 1
    assert recording_names(rrd) == ["separation: test"]


def test_rrd_body_transforms(case, rrd):
    model, bodies, _, trace, _ = case
    chunks = read_chunks(rrd)
    (origin,) = [
        np.ravel(rb.column("origin_m").to_pylist())
        for rb in (c.to_record_batch() for c in chunks["world"])
        if "origin_m" in rb.schema.names
    ]
    np.testing.assert_array_equal(origin, trace["pos_m"][0, 0])
    for i, body in enumerate(bodies):
        entity = vehicle_record.body_entity(body)
        t, trans = series(chunks[entity], "Transform3D:translation")
        _, quat = series(chunks[entity], "Transform3D:quaternion")
        assert len(trans) == len(quat) == len(trace["t_s"]), body
        np.testing.assert_allclose(t, trace["t_s"], atol=1e-9)
        np.testing.assert_allclose(
            np.array([v[0] for v in trans]), trace["pos_m"][:, i] - origin, atol=1e-4
        )
        q = trace["quat_wxyz"][:, i]
        np.testing.assert_allclose(
            np.array([v[0] for v in quat]), np.c_[q[:, 1:], q[:, :1]], atol=1e-6
        )
        # the body's geometry, static, under its own entity
        geoms = [e for e in chunks if e.startswith(entity + "/geom/")]
        collision = [e for e in chunks if e.startswith(entity + "/collision/")]
        assert geoms and collision, body
        assert all(c.is_static for e in geoms for c in chunks[e])
        assert f"world/trajectory/{body}" in chunks


def _static_column(chunk_list, column: str):
    (value,) = [
        rb.column(column).to_pylist()[0]
        for rb in (c.to_record_batch() for c in chunk_list if c.is_static)
        if column in rb.schema.names
    ]
    return np.array(value)


def test_rrd_draws_meshes_and_capsules_in_the_body_frame(rrd):
    chunks = read_chunks(rrd)
    entity = vehicle_record.body_entity("stage_0")
    vert = _static_column(chunks[f"{entity}/geom/stage_0_nose"], "Mesh3D:vertex_positions")
    # MuJoCo recentres a mesh on compiling; placed by its geom, it is where the MJCF put it
    expected = np.array(NOSE_VERTICES.split(), dtype=float).reshape(-1, 3) + [0.8, 0, 0]
    np.testing.assert_allclose(np.unique(vert.round(5), axis=0), np.unique(expected, axis=0))
    cap = chunks[f"{entity}/geom/stage_0_strut"]
    base = _static_column(cap, "Capsules3D:translations")
    # the capsule's axis is body x: it starts a half-length aft of its centre
    np.testing.assert_allclose(base, [[-0.3, 0.45, 0.0]], atol=1e-6)
    np.testing.assert_allclose(_static_column(cap, "Capsules3D:lengths"), [0.6], atol=1e-6)


def test_place_poses_every_body(case):
    model, bodies, _, trace, _ = case
    data = mujoco.MjData(model)
    ids = vehicle.body_ids(model, bodies)
    k = len(trace["t_s"]) - 1
    vehicle.place(model, data, ids, trace["pos_m"][k], trace["quat_wxyz"][k])
    np.testing.assert_allclose(data.xpos[ids], trace["pos_m"][k], atol=1e-9)
    rigid = [i for i, b in enumerate(bodies) if b != "chute"]
    np.testing.assert_allclose(
        data.xquat[[ids[i] for i in rigid]], trace["quat_wxyz"][k][rigid], atol=1e-12
    )


def test_rrd_pair_series(case, rrd):
    _, _, pairs, trace, _ = case
    chunks = read_chunks(rrd)
    for j, (name, _, _) in enumerate(pairs):
        for kind, key in (("d_rel", "d_rel_m"), ("clearance", "clearance_m")):
            t, vals = series(chunks[vehicle_record.series_entity(kind, name)], "Scalars:scalars")
            got = np.array([v[0] for v in vals])
            assert len(got) == len(trace["t_s"]), (name, kind)
            expected = np.where(np.isfinite(trace[key][:, j]), trace[key][:, j], np.nan)
            np.testing.assert_array_equal(got, expected)  # float64: exact; inf as a gap
    _, safe = series(chunks[vehicle_record.SAFE_PATH], "Scalars:scalars")
    assert [v[0] for v in safe] == [SAFE_M, SAFE_M]
    t, text = series(chunks["events"], "TextLog:text")
    assert [v[0] for v in text] == ["weld clamp released", "hinge left released"]
    np.testing.assert_allclose(t, [0.0, 0.12])


def _views(container) -> list:
    out = []
    for c in container.contents:
        out += _views(c) if hasattr(c, "active_tab") else [c]
    return out


def test_blueprint_shows_every_pair_and_chases_the_reference_body(case):
    _, bodies, pairs, trace, _ = case
    bp = vehicle_record.vehicle_blueprint(bodies, pairs, mach=True)
    views = {v.name: v for v in _views(bp.root_container)}
    ref = vehicle_record.reference_body(bodies, pairs)
    assert ref == pairs[0][1]
    chase = views[f"bodies ({ref} frame)"]
    assert str(chase.origin) == vehicle_record.body_entity(ref)
    for kind in ("d_rel", "clearance"):
        shown = {str(p) for p in views[f"{kind} [m]"].contents}
        assert {vehicle_record.series_entity(kind, p[0]) for p in pairs} <= shown
    assert vehicle_record.SAFE_PATH in {str(p) for p in views["d_rel [m]"].contents}
    assert {vehicle_record.series_entity("mach", b) for b in bodies} == {
        str(p) for p in views["Mach"].contents
    }
    # the chase eye holds every body over the run, in the reference body's frame
    rel = trace["pos_m"] - trace["pos_m"][:1, :1]
    eyes = vehicle_record.view_eyes(bodies, pairs, rel, trace["quat_wxyz"], 1.0)
    target = np.array(eyes["chase"].look_target)
    assert np.linalg.norm(target) < np.abs(rel[-1] - rel[-1, 0]).max()


def test_rrd_rejects_a_bad_trace(case, tmp_path):
    model, bodies, pairs, trace, events = case
    bad = dict(trace, d_rel_m=trace["d_rel_m"][:, :1])
    with pytest.raises(ValueError, match="d_rel_m"):
        vehicle_record.write_vehicle_recording(
            tmp_path / "x.rrd", model, bodies, pairs, bad, events, title="x", safe_distance_m=1
        )
    with pytest.raises(ValueError, match="nobody"):
        vehicle_record.write_vehicle_recording(
            tmp_path / "x.rrd",
            model,
            bodies,
            (("p", bodies[0], "nobody"),),
            dict(trace, d_rel_m=trace["d_rel_m"][:, :1], clearance_m=trace["d_rel_m"][:, :1]),
            events,
            title="x",
            safe_distance_m=1,
        )


# ------------------------------------------------------------------ figures
def _legend(ax) -> list[str]:
    return [t.get_text() for t in ax.get_legend().get_texts()]


def test_figures_name_every_pair_and_body(case, tmp_path):
    import matplotlib.pyplot as plt

    _, bodies, pairs, trace, _ = case
    paths = vehicle_plots.write_vehicle_plots(
        tmp_path / "fig", bodies, pairs, trace, safe_distance_m=SAFE_M
    )
    assert [p.name for p in paths] == list(vehicle_plots.FILES)
    assert all(p.is_file() and p.stat().st_size > 10_000 for p in paths)
    fig = vehicle_plots.pair_distances_figure(bodies, pairs, trace, safe_distance_m=SAFE_M)
    for ax in fig.axes:
        assert {p[0] for p in pairs} <= set(_legend(ax))
    assert f"safe {SAFE_M:g} m" in _legend(fig.axes[0])
    plt.close(fig)
    # each pair's own safe distance goes on the axis of what it measures
    lines = [("clearance", 4.5)] + [("d_rel", 7.5)] * (len(pairs) - 1)
    fig = vehicle_plots.pair_distances_figure(
        bodies, pairs, trace, safe_distance_m=SAFE_M, safe_lines=lines
    )
    assert "safe 4.5 m" in _legend(fig.axes[1]) and "safe 4.5 m" not in _legend(fig.axes[0])
    assert ("safe 7.5 m" in _legend(fig.axes[0])) == (len(pairs) > 1)
    assert f"safe {SAFE_M:g} m" not in _legend(fig.axes[0]) + _legend(fig.axes[1])
    plt.close(fig)
    fig = vehicle_plots.trajectories_figure(bodies, trace)
    for ax in fig.axes:
        assert _legend(ax) == list(bodies)
    plt.close(fig)


# ------------------------------------------------------------------ video
VIDEO = {"fps": 10, "width": 320, "height": 180, "duration_s": 0.5}
# sum over RGB of |pixel - background|, the most of the 3 x 3 pixels about a CG (the
# names are drawn 8 px or more away from it)
BODY_CONTRAST = 80


def _frames(path: Path) -> list[np.ndarray]:
    import imageio_ffmpeg

    gen = imageio_ffmpeg.read_frames(str(path))
    w, h = next(gen)["size"]
    return [np.frombuffer(f, np.uint8).reshape(h, w, 3) for f in gen]


@pytest.mark.slow
def test_video_frames_show_every_body(case, tmp_path):
    from sepmj.views import vehicle_video

    model, bodies, pairs, trace, events = case
    path = vehicle_video.render_vehicle_video(
        tmp_path / "v.mp4", model, bodies, pairs, trace, events, **VIDEO
    )
    frames = _frames(path)
    n = int(np.floor(VIDEO["duration_s"] * VIDEO["fps"] + 1e-9)) + 1
    assert len(frames) == n
    w, h = VIDEO["width"], VIDEO["height"]
    views = vehicle_video.camera_views(model, bodies, pairs, trace, w, h)
    times, ks = vehicle_video.frame_samples(trace["t_s"], _spec())
    assert len(times) == n
    bg = np.array(vehicle_video.BG_RGB, dtype=int)
    fovy = float(model.vis.global_.fovy)
    for f in (0, n - 1):
        img, k = frames[f].astype(int), int(ks[f])
        u, v = framing_project(views[k], trace["pos_m"][k], w, h, fovy)
        for i, body in enumerate(bodies):
            assert 0 <= u[i] < w and 0 <= v[i] < h, (body, f)
            px = img[int(v[i]) - 1 : int(v[i]) + 2, int(u[i]) - 1 : int(u[i]) + 2]
            contrast = np.abs(px - bg).sum(axis=-1).max()
            assert contrast > BODY_CONTRAST, (body, f, contrast)
        # and the corner right of the scale bar, far from the bodies, is background
        assert np.abs(img[h - 6, w - 6] - bg).sum() < 30
    assert not np.array_equal(frames[0], frames[-1])


def _spec():
    from sepmj.views.video.timeline import RenderSpec

    return RenderSpec(
        width=VIDEO["width"], height=VIDEO["height"], fps=VIDEO["fps"], end_s=VIDEO["duration_s"]
    )


def framing_project(view, p, w, h, fovy):
    from sepmj.views.video import framing

    return framing.project_view(view, p, w, h, fovy)


def test_video_without_gl_says_what_to_install(case, tmp_path, monkeypatch):
    from sepmj.core.errors import SepmjError
    from sepmj.views import vehicle_video

    model, bodies, pairs, trace, events = case
    monkeypatch.setattr(vehicle_video, "_bound_backend", lambda: "")
    monkeypatch.setenv("MUJOCO_GL", "nogl")  # the worker tries only the one asked for
    with pytest.raises(SepmjError, match="no headless OpenGL backend works"):
        vehicle_video.render_vehicle_video(
            tmp_path / "v.mp4", model, bodies, pairs, trace, events, **VIDEO
        )
    assert not (tmp_path / "v.mp4").exists()


def test_a_single_body_without_pairs(tmp_path):
    """The `single` scenario's vehicle: one body, no pairs, nothing to separate from."""
    model, bodies, pairs, trace, events = vehicle_case(1, point_mass=False)
    assert bodies == ("stage_0",) and pairs == ()
    path = vehicle_record.write_vehicle_recording(
        tmp_path / "one.rrd", model, bodies, pairs, trace, events, title="one", safe_distance_m=1
    )
    chunks = read_chunks(path)
    _, trans = series(chunks[vehicle_record.body_entity("stage_0")], "Transform3D:translation")
    assert len(trans) == len(trace["t_s"])
    assert not [e for e in chunks if e.startswith(("plots/d_rel/stage", "plots/clearance/"))]
    written = vehicle_plots.write_vehicle_plots(
        tmp_path / "fig", bodies, pairs, trace, safe_distance_m=1
    )
    assert all(p.is_file() for p in written)
