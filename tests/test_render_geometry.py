"""The drawing's geometry, without OpenGL: canopy sizes, rigging, layout, cameras."""

from __future__ import annotations

import numpy as np
import pytest

from sepmj.views.video import canopy, framing
from sepmj.views.video.layout import INSETS, Layout
from sepmj.views.video.timeline import RenderSpec

GEOM_TOL_M = 1e-9  # closed-form placements, double precision
MESH_TOL_M = 1e-6  # the compiled mesh is stored in float32


def test_nominal_diameter_from_drag_area():
    # reefed paper canopy: S0 = 0.35 / 0.5 = 0.7 m2, D0 = sqrt(4 * 0.7 / pi)
    assert canopy.nominal_diameter_m(0.35) == pytest.approx(np.sqrt(2.8 / np.pi), rel=1e-12)
    assert canopy.nominal_diameter_m(0.65) == pytest.approx(np.sqrt(5.2 / np.pi), rel=1e-12)
    assert canopy.nominal_diameter_m(0.0) == 0.0 and canopy.nominal_diameter_m(-1.0) == 0.0


def test_rigging_points_along_the_riser():
    apex = np.array([10.0, 2.0, 500.0])
    attach = apex + 7.0 * np.array([0.6, 0.0, 0.8])
    rig = canopy.rigging(apex, attach, 0.35)
    axis = (attach - apex) / 7.0
    assert rig["rot"][:, 2] == pytest.approx(axis, abs=GEOM_TOL_M)
    assert rig["rot"].T @ rig["rot"] == pytest.approx(np.eye(3), abs=GEOM_TOL_M)
    d0 = canopy.nominal_diameter_m(0.35)
    assert rig["dp_m"] == pytest.approx(canopy.K_P * d0)
    rim = rig["skirt"] - apex
    depth = canopy.CANOPY_DEPTH * rig["dp_m"]
    assert rim @ axis == pytest.approx(np.full(canopy.N_LINES, depth), abs=GEOM_TOL_M)
    radial = rim - np.outer(rim @ axis, axis)
    assert np.linalg.norm(radial, axis=1) == pytest.approx(rig["dp_m"] / 2, abs=GEOM_TOL_M)
    conf = rig["confluence"] - apex
    assert conf == pytest.approx((depth + canopy.L_S * d0) * axis, abs=GEOM_TOL_M)


def test_confluence_never_passes_the_attachment():
    apex = np.zeros(3)
    attach = np.array([0.5, 0.0, 0.0])  # riser far shorter than the lines (bag just out)
    rig = canopy.rigging(apex, attach, 0.65)
    assert 0 < rig["confluence"][0] < attach[0]


def test_canopy_mesh_is_a_closed_dome_of_unit_diameter():
    v, f = canopy.canopy_mesh()
    assert np.hypot(v[:, 0], v[:, 1]).max() == pytest.approx(0.5)
    assert v[:, 2].min() == pytest.approx(0.0) and v[:, 2].max() == pytest.approx(
        canopy.CANOPY_DEPTH
    )
    edges = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
    _, count = np.unique(edges, axis=0, return_counts=True)
    assert (count == 2).all()  # closed: every edge shared by exactly two faces


def test_render_model_copies_the_stage_geometry_and_undoes_the_mesh_frame(paper):
    import mujoco

    from sepmj.sim import model as vm
    from sepmj.views.video import scene

    v = vm.build(paper)
    rm = scene.build(v, 1280, 720)
    m = rm.model
    assert m.nq == 0 and m.nmocap == 2  # drawing only: no joints, the stages are mocap
    for name in scene.STAGE_BODIES:
        for g in rm.stage_geoms[name]:
            gname = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g)
            src = mujoco.mj_name2id(v.model, mujoco.mjtObj.mjOBJ_GEOM, gname)
            assert v.model.geom_bodyid[src] == v.body[name]
            for attr in ("geom_size", "geom_pos", "geom_quat", "geom_type"):
                assert np.array_equal(getattr(m, attr)[g], getattr(v.model, attr)[src]), attr
    mid = rm.canopy_mesh
    vc = m.mesh_vert[m.mesh_vertadr[mid] : m.mesh_vertadr[mid] + m.mesh_vertnum[mid]]
    pos, rot = rm.canopy_frame
    built, _ = canopy.canopy_mesh()
    assert (rot @ vc.T).T + pos == pytest.approx(built, abs=MESH_TOL_M)
    assert rm.riser_length_m == paper.parachute.riser_length_m


def test_render_model_leaves_the_physics_model_alone(paper):
    from sepmj.sim import model as vm
    from sepmj.views.video import scene

    v = vm.build(paper)
    before = {a: getattr(v.model, a).copy() for a in ("geom_size", "geom_rgba", "body_mass")}
    ow = v.model.vis.global_.offwidth
    scene.build(v, 3840, 2160)
    for a, x in before.items():
        assert np.array_equal(getattr(v.model, a), x), a
    assert v.model.vis.global_.offwidth == ow


@pytest.mark.parametrize("size", [(1280, 720), (640, 720), (320, 180), (1920, 1080)])
def test_layout_fits_the_frame_without_overlaps(size):
    w, h = size
    lay = Layout.of(w, h)
    rects = [lay.hud, lay.chart, *lay.insets.values()]
    for x, y, rw, rh in [lay.main, *rects]:
        assert x >= 0 and y >= 0 and x + rw <= w and y + rh <= h and rw > 0 and rh > 0
    for i, a in enumerate(rects):
        for b in rects[i + 1 :]:
            sep = a[0] + a[2] <= b[0] or b[0] + b[2] <= a[0] or a[1] + a[3] <= b[1]
            assert sep or b[1] + b[3] <= a[1], (a, b)
    for n in INSETS:  # the close-ups are beside or below the wide view, never on it
        x, y, _, _ = lay.insets[n]
        assert x >= lay.main[2] or y >= lay.main[3]
    assert lay.main[2] % 2 == 0 and lay.main[3] % 2 == 0


def test_wide_view_keeps_the_points_in_the_free_area():
    pts = np.zeros((50, 2, 3))
    pts[:, 1] = np.linspace(0, 100, 50)[:, None] * np.array([0.8, 0.05, 0.6])
    free = (0.0, 0.3, 1.0, 1.0)
    views = framing.wide_views(pts, 1.25, 45.0, free, 0.02)
    fwd, right, up = framing.basis(framing.AZIMUTH_DEG, framing.WIDE_ELEVATION_DEG)
    ty = np.tan(np.radians(22.5))
    for k, v in enumerate(views):
        cam = np.array(v.lookat_m) - v.distance_m * fwd
        for p in pts[k]:
            rel = p - cam
            x = (rel @ right) / (rel @ fwd) / (1.25 * ty)  # -1 .. 1 across the width
            y = (rel @ up) / (rel @ fwd) / ty  # -1 bottom .. 1 top
            assert -1 <= x <= 1, (k, x)
            assert 1 - 2 * free[3] <= y <= 1 - 2 * free[1], (k, y)


def test_frame_size_checks():
    from sepmj.core.errors import SepmjError

    RenderSpec().check()
    for bad in (
        RenderSpec(321, 180),
        RenderSpec(100000, 720),
        RenderSpec(1280, 2),
        RenderSpec(fps=0.0),
        RenderSpec(fps=float("nan")),
    ):
        with pytest.raises(SepmjError):
            bad.check()


def test_the_cli_default_is_the_video_the_pixel_tests_count():
    from sepmj.cli.main import build_parser

    a = build_parser().parse_args(["render"])
    spec = RenderSpec(a.width, a.height, a.fps, a.start, a.end)
    assert spec == RenderSpec() == RenderSpec(1280, 720, 30.0)
    assert a.out.endswith(".mp4")
