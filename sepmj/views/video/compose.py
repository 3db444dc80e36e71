"""Frames of one traced run: a wide view, close-ups, and the overlay.

`SeparationRenderer.frame(t)` gives the RGB frame; `segmentation(t)` gives,
from MuJoCo's segmentation rendering of the very same views, which body or
extra each visible pixel shows, which is what the tests count.
"""

from __future__ import annotations

import os

import numpy as np

from sepmj.core.errors import SepmjError
from sepmj.views.video import extras, framing, hud, overlay, scene
from sepmj.views.video.layout import INSETS, Layout
from sepmj.views.video.timeline import RenderSpec, Run

CLOSEUP_FIELD_M = {"booster": 5.0, "payload": 8.5}  # 2.0 m and 4.5 m stages, with room
CHUTE_FIELD_MIN_M = 1.5  # the bag (0.35 m) or a just-stretched canopy, large
SEG_OVERLAY = -1  # segmentation label of pixels the overlay covers
RINGS_M = (25.0, 50.0, 75.0, 100.0, 150.0, 200.0)
SKY_ZENITH_RGB = np.array([92, 148, 224])  # daylight blue overhead
SKY_HORIZON_RGB = np.array([219, 232, 247])  # hazy towards the horizon


class Sky:
    """The sky of one view size and elevation: a colour per image row.

    The GL background (no skybox: texturing it costs software GL a quarter of a
    frame) is pure black; `paint` fills it, only in the rows above the ground
    plane's edge, where background can show.
    """

    def __init__(self, height: int, width: int, elevation_deg: float, fovy_deg: float) -> None:
        f = height / (2 * np.tan(np.radians(fovy_deg) / 2))
        self.up = np.arctan((height / 2 - 0.5 - np.arange(height)) / f) + np.radians(elevation_deg)
        w = np.sqrt(np.clip(np.sin(self.up), 0, 1))[:, None]
        rows = ((1 - w) * SKY_HORIZON_RGB + w * SKY_ZENITH_RGB).astype(np.uint8)
        self.img = np.ascontiguousarray(np.broadcast_to(rows[:, None, :], (height, width, 3)))

    def paint(self, img: np.ndarray, cam_pos_m: np.ndarray, ground_half_m: float) -> np.ndarray:
        """Fill img's black background with sky, for a camera at cam_pos_m (3,), m."""
        reach = max(ground_half_m - float(np.abs(cam_pos_m[:2]).max()), 1.0)
        edge = -np.arctan2(max(float(cam_pos_m[2]), 0.0), reach) - np.radians(1.0)
        n = int(np.searchsorted(-self.up, -edge))  # rows above the plane's edge
        top = img[:n]
        bg = (top[..., 0] | top[..., 1] | top[..., 2]) == 0  # faster than any(axis=2)
        top[bg] = self.img[:n][bg]
        return img


def _renderer(m, h: int, w: int):
    import mujoco

    try:
        return mujoco.Renderer(m, h, w)
    except Exception as e:  # noqa: BLE001 - any GL failure is the user's environment
        raise SepmjError(
            f"cannot create an OpenGL renderer (MUJOCO_GL={os.environ.get('MUJOCO_GL', '')}): {e}"
        ) from None


class SeparationRenderer:
    """Draws frames of one traced world.

    Args:
        vehicle: the run's compiled vehicle (sepmj.sim.model.Vehicle); only read.
        tr: the run's trace arrays (`Trace.arrays()`).
        spec: size, rate and window.
        world: which world of the trace.
        label: a run name shown on the HUD ("" for none).
        safe_distance_m: drawn as the red ring and the strip chart's safe line, m.
    """

    def __init__(
        self,
        vehicle,
        tr: dict,
        spec: RenderSpec,
        world: int = 0,
        *,
        label: str = "",
        safe_distance_m: float = 15.0,
    ) -> None:
        import mujoco

        self.mj = mujoco
        self.spec = spec
        self.run = Run(vehicle, tr, world, label, safe_distance_m)
        self.layout = Layout.of(spec.width, spec.height)
        self.rm = scene.build(vehicle, spec.width, spec.height)
        self.m = self.rm.model
        self.d = mujoco.MjData(self.m)
        self.fovy = float(self.m.vis.global_.fovy)
        self.opt = mujoco.MjvOption()
        self.opt.geomgroup[:] = [1, 1, 1, 0, 0, 0]
        self.cam = mujoco.MjvCamera()
        _, _, iw, ih = self.layout.insets["booster"]
        _, _, mw, mh = self.layout.main
        self.main = _renderer(self.m, mh, mw)
        self.inset = _renderer(self.m, ih, iw)
        self.labels = self.rm.body_of_geom()
        self.sky_main = Sky(mh, mw, framing.WIDE_ELEVATION_DEG, self.fovy)
        self.sky_inset = Sky(ih, iw, framing.CLOSEUP_ELEVATION_DEG, self.fovy)
        self.ground_half_m = float(self.m.geom_size[self.rm.ground, :2].min())
        self.chart_runs: list = [(self.run, hud.CURVE_RGB)]  # (Run, rgb) the chart plots
        self.label_rgb = hud.CURVE_RGB if label else overlay.RUN_LABEL_RGB
        self.views_cache: dict | None = None
        self.chart: hud.StripChart | None = None  # built on the first frame
        run = self.run
        pts = np.stack(
            [
                run.series("booster_pos"),
                run.series("payload_pos"),
                np.where(
                    run.series("ejected")[:, None],
                    run.series("chute_pos"),
                    run.series("payload_pos"),
                ),
            ],
            axis=1,
        )
        ts = tr["t_s"]
        mb, mp = (
            float(vehicle.model.body_subtreemass[vehicle.body[n]]) for n in ("booster", "payload")
        )
        self.barycentre = (mb * pts[:, 0] + mp * pts[:, 1]) / (mb + mp)  # (T, 3) m
        _, right, up = framing.basis(framing.AZIMUTH_DEG, framing.WIDE_ELEVATION_DEG)
        ring = 1.05 * safe_distance_m * np.array([right, -right, up, -up])
        pts = np.concatenate([pts, pts[:, :1] + ring[None]], axis=1)  # the safe ring in view
        self.wide = framing.wide_views(
            pts, mw / mh, self.fovy, self.layout.free, float(ts[1] - ts[0])
        )
        c = np.where(ts > 0, run.series("clearance"), np.inf)
        self.min_clear = np.minimum.accumulate(np.where(np.isfinite(c), c, np.inf))

    # ------------------------------------------------------------------ state
    def _state(self, t: float) -> int:
        """Pose the mocap stages at the trace sample of t; returns its index."""
        run, d = self.run, self.d
        k = run.sample(t)
        for name in scene.STAGE_BODIES:
            i = self.rm.mocap[name]
            d.mocap_pos[i] = run.at(f"{name}_pos", k)
            d.mocap_quat[i] = run.at(f"{name}_quat", k)
        self.mj.mj_kinematics(self.m, d)
        return k

    def chute_view(self, k: int) -> tuple[np.ndarray, float]:
        """Close-up centre (3,) m and field width, m, for the parachute at sample k."""
        run = self.run
        apex, attach = run.at("chute_pos", k), run.at("riser_attach", k)
        if int(run.at("phase", k)) < 2:
            return apex, CHUTE_FIELD_MIN_M
        rig = extras.canopy.rigging(apex, attach, float(run.at("chute_cd_s", k)))
        reach = float(np.linalg.norm(rig["confluence"] - apex))
        # the whole dome (radius dp/2 about the apex) and the lines to the confluence
        field = max(CHUTE_FIELD_MIN_M, 1.5 * reach + rig["dp_m"])
        return apex + 0.4 * (rig["confluence"] - apex), field

    def views(self, k: int) -> dict[str, framing.View]:
        """The wide view ("main") and each close-up at sample k."""
        run, aspect = self.run, self.layout.insets["booster"][2] / self.layout.insets["booster"][3]
        out = {"main": self.wide[k]}
        for name in ("booster", "payload"):
            out[name] = framing.closeup(
                run.at(f"{name}_pos", k), CLOSEUP_FIELD_M[name], aspect, self.fovy
            )
        centre, field = self.chute_view(k)
        out["chute"] = framing.closeup(centre, field, aspect, self.fovy)
        return out

    # ------------------------------------------------------------ drawing
    def _draw(self, r, view: framing.View, k: int, wide: bool) -> None:
        view.apply(self.cam)
        r.update_scene(self.d, camera=self.cam, scene_option=self.opt)
        run = self.run
        w = extras.SceneWriter(r.scene, self.rm.extra)
        w.parachute(
            run.at("chute_pos", k),
            run.at("riser_attach", k),
            float(run.at("chute_cd_s", k)),
            int(run.at("phase", k)),
            bool(run.at("ejected", k)),
            self.rm.canopy_mesh,
            self.rm.canopy_frame,
        )
        if wide:
            self._trails(w, k)
            self._rings(w, k, r.scene.camera[0])

    def _trails(self, w: extras.SceneWriter, k: int) -> None:
        run, ts = self.run, self.run.tr["t_s"]
        dt = float(ts[1] - ts[0])
        step = max(1, int(round(extras.TRAIL_STEP_S / dt)))
        k0 = max(0, k - int(round(extras.TRAIL_S / dt)))
        idx = list(range(k, k0 - 1, -step))[::-1]
        if len(idx) < 2:
            return
        bary = self.barycentre
        for body in ("booster", "payload", "chute"):
            sel = idx
            if body == "chute":
                ej = run.series("ejected")
                sel = [i for i in idx if ej[i]]
                if len(sel) < 2:
                    continue
            # in the frame moving with the stages' centre of mass: where a chase plane
            # sees each body come from (in the launch frame all three share one path)
            pts = run.series(f"{body}_pos")[sel] - bary[sel] + bary[k]
            w.trail(body, pts)

    def rings_at(self, k: int) -> list[float]:
        """Radii of the distance rings drawn about the booster at sample k, m."""
        d = float(self.run.at("d_rel", k))
        out = [self.run.safe_distance_m]
        for r in RINGS_M:
            out.append(r)
            if r > d:
                break
        return out

    def ring_plane(self, k: int, glcam) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Centre (3,) and unit in-plane vectors e1, e2 (3,) of the rings at sample k:
        the plane holding the booster-to-payload line, facing the camera most."""
        run = self.run
        c = run.at("booster_pos", k)
        rel = run.at("payload_pos", k) - c
        fwd = np.array(glcam.forward)
        e1 = rel / max(np.linalg.norm(rel), 1e-9)
        e2 = np.cross(fwd, e1)
        e2 /= max(np.linalg.norm(e2), 1e-9)
        return c, e1, e2

    def _rings(self, w: extras.SceneWriter, k: int, glcam) -> None:
        c, e1, e2 = self.ring_plane(k, glcam)
        for i, r in enumerate(self.rings_at(k)):
            rgba = extras.SAFE_RING_RGBA if i == 0 else extras.RING_RGBA
            w.ring(c, e1, e2, r, rgba, width_px=3 if i == 0 else 2)

    def _render_all(self, k: int, segment: bool) -> tuple[np.ndarray, dict]:
        """Every view of sample k composed into one (H, W, ...) array, and the glcams."""
        views = self.views_cache = self.views(k)
        r = self.main
        (r.enable_segmentation_rendering if segment else r.disable_segmentation_rendering)()
        self._draw(r, views["main"], k, wide=True)
        main = r.render()
        if not segment:
            self.sky_main.paint(main, r.scene.camera[0].pos, self.ground_half_m)
        if segment:
            out = np.full((self.spec.height, self.spec.width, 2), -1, dtype=main.dtype)
        else:
            out = np.empty((self.spec.height, self.spec.width, 3), dtype=np.uint8)
            out[:] = self.layout.sidebar_rgb
        out[: main.shape[0], : main.shape[1]] = main
        cams = {"main": _glcam_copy(r.scene.camera[0])}
        ri = self.inset
        (ri.enable_segmentation_rendering if segment else ri.disable_segmentation_rendering)()
        for name in INSETS:
            x, y, iw, ih = self.layout.insets[name]
            self._draw(ri, views[name], k, wide=False)
            sub = ri.render()
            if not segment:
                self.sky_inset.paint(sub, ri.scene.camera[0].pos, self.ground_half_m)
            out[y : y + ih, x : x + iw] = sub
            cams[name] = _glcam_copy(ri.scene.camera[0])
        return out, cams

    def frame(self, t: float, overlay_on: bool = True) -> np.ndarray:
        """One (H, W, 3) uint8 frame at time t (s after release)."""
        k = self._state(t)
        img, cams = self._render_all(k, segment=False)
        if overlay_on:
            img, _ = overlay.draw(self, img, k, cams)
        return img

    def segmentation(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """What each pixel of the frame at t shows, from segmentation renders.

        Returns:
            labels (H, W) int: 0 sky or nothing, 1 booster, 2 payload, 3 + i the
            extra scene.EXTRAS[i], -2 the ground, SEG_OVERLAY under the overlay;
            view (H, W) int: 0 the wide view, 1 + i the close-up INSETS[i], -1 the
            sidebar around the close-ups.
        """
        k = self._state(t)
        seg, cams = self._render_all(k, segment=True)
        geom = np.where(seg[..., 1] == int(self.mj.mjtObj.mjOBJ_GEOM), seg[..., 0], -1)
        labels = np.where(geom >= 0, self.labels[np.clip(geom, 0, None)], 0)
        labels[geom == self.rm.ground] = -2
        _, mask = overlay.draw(self, None, k, cams)
        view = self.view_map()
        labels[mask | (view < 0)] = SEG_OVERLAY
        return labels, view

    def view_map(self) -> np.ndarray:
        """(H, W) int: which view each pixel of a frame comes from (0 wide, 1+i inset i)."""
        v = np.full((self.spec.height, self.spec.width), -1, dtype=np.int64)
        v[: self.layout.main[3], : self.layout.main[2]] = 0
        for i, name in enumerate(INSETS):
            x, y, iw, ih = self.layout.insets[name]
            v[y : y + ih, x : x + iw] = 1 + i
        return v

    def close(self) -> None:
        self.main.close()
        self.inset.close()


class _GLCam:
    """The parts of an mjvGLCamera that projection needs, copied (the scene is reused)."""

    def __init__(self, c) -> None:
        self.pos, self.forward, self.up = np.array(c.pos), np.array(c.forward), np.array(c.up)
        self.frustum_near = float(c.frustum_near)
        self.frustum_top, self.frustum_bottom = float(c.frustum_top), float(c.frustum_bottom)


def _glcam_copy(c) -> _GLCam:
    return _GLCam(c)


class CompareRenderer:
    """Two runs side by side on one clock: a Monte Carlo sample and the nominal.

    Each half is a SeparationRenderer of (width / 2) x height with its own
    label; both strip charts plot both runs' d_rel, in the same two colours.

    Args:
        left, right: (vehicle, trace arrays, label) of each run.
        spec: the whole frame's size, rate and window.
        safe_distance_m: the safe distance, m.
    """

    SAMPLE_RGB, NOMINAL_RGB = hud.CURVE_RGB, hud.OTHER_RGB

    def __init__(
        self, left: tuple, right: tuple, spec: RenderSpec, *, safe_distance_m: float = 15.0
    ) -> None:
        from dataclasses import replace

        half = replace(spec, width=spec.width // 2 // 2 * 2)
        self.spec = spec
        self.panels = [
            SeparationRenderer(v, tr, half, label=lab, safe_distance_m=safe_distance_m)
            for v, tr, lab in (left, right)
        ]
        a, b = self.panels
        for p, rgb in zip(self.panels, (self.SAMPLE_RGB, self.NOMINAL_RGB), strict=True):
            p.label_rgb = rgb
            p.chart_runs = [(b.run, self.NOMINAL_RGB), (a.run, self.SAMPLE_RGB)]

    def _join(self, parts: list[np.ndarray], fill) -> np.ndarray:
        h, w = self.spec.height, self.spec.width
        out = np.full((h, w) + parts[0].shape[2:], fill, dtype=parts[0].dtype)
        x = 0
        for p in parts:
            out[:, x : x + p.shape[1]] = p
            x = w - p.shape[1]
        return out

    def frame(self, t: float, overlay_on: bool = True) -> np.ndarray:
        """One (H, W, 3) uint8 frame at time t (s after release): sample left, nominal right."""
        img = self._join([p.frame(t, overlay_on) for p in self.panels], 0)
        mid = self.panels[0].spec.width
        img[:, mid - 2 : mid + 2] = 20  # the divider
        return img

    def segmentation(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """As SeparationRenderer.segmentation; view ids of the right half are offset by 4."""
        (la, va), (lb, vb) = (p.segmentation(t) for p in self.panels)
        labels = self._join([la, lb], SEG_OVERLAY)
        mid = self.panels[0].spec.width
        labels[:, mid - 2 : mid + 2] = SEG_OVERLAY
        return labels, self._join([va, vb + 1 + len(INSETS)], -1)

    def close(self) -> None:
        for p in self.panels:
            p.close()
