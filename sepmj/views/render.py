"""Headless rendering of a separation with MuJoCo's `Renderer`.

The GL backend is chosen before MuJoCo is imported, since MuJoCo binds it at
import time: MUJOCO_GL if the user set it (only that one), else EGL and then
OSMesa. Each candidate is probed in a subprocess; if none works the error says
which were tried and which system package provides each.

Frames are drawn from a traced run: the engine's time series set the bodies'
poses (no re-simulation), the parachute's visual sphere grows with its S*C_D,
the riser is MuJoCo's own tendon drawing, and a text overlay gives time,
d_rel, clearance and the current event. MP4 goes through the ffmpeg that ships
inside the imageio-ffmpeg wheel; GIF and PNG through Pillow.
"""

from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sepmj.core.errors import SepmjError

GL_PACKAGES = {
    "egl": "EGL: Debian packages libegl1 and libegl-mesa0 (Mesa's EGL, GPU or software)",
    "osmesa": "OSMesa: Debian package libosmesa6 (Mesa's off-screen software renderer)",
}
_PROBE = """
import warnings
warnings.simplefilter("ignore")
import mujoco
m = mujoco.MjModel.from_xml_string('<mujoco><worldbody><geom size="1"/></worldbody></mujoco>')
r = mujoco.Renderer(m, 16, 16)
r.update_scene(mujoco.MjData(m))
assert r.render().shape == (16, 16, 3)
r.close()
"""


def select_gl_backend() -> str:
    """Pick and export a working headless GL backend, or raise SepmjError.

    Must run before `mujoco` is imported in this process.
    """
    requested = os.environ.get("MUJOCO_GL", "").strip().lower()
    candidates = [requested] if requested else ["egl", "osmesa"]
    tried = []
    for b in candidates:
        env = dict(os.environ, MUJOCO_GL=b, PYOPENGL_PLATFORM=b)
        try:
            r = subprocess.run(
                [sys.executable, "-c", _PROBE], env=env, capture_output=True, text=True, timeout=120
            )
            ok, why = r.returncode == 0, (r.stderr.strip().splitlines() or ["failed"])[-1]
        except subprocess.TimeoutExpired:
            ok, why = False, "timed out"
        if ok:
            os.environ["MUJOCO_GL"] = b
            os.environ["PYOPENGL_PLATFORM"] = b
            return b
        tried.append(f"{b} ({why})")
    hints = "; ".join(GL_PACKAGES.get(b, f"{b}: not a headless backend") for b in candidates)
    raise SepmjError(
        f"no headless OpenGL backend works: tried {', '.join(tried)}. "
        f"Install one: {hints}. Or set MUJOCO_GL=egl or MUJOCO_GL=osmesa."
    )


@dataclass(frozen=True)
class RenderSpec:
    """What to render: size in pixels, frames per second, window [s after release]."""

    width: int = 640
    height: int = 360
    fps: float = 30.0
    start_s: float | None = None
    end_s: float | None = None
    camera: str = "chase"


EVENT_NAMES = {1: "bag ejection", 2: "line stretch, reefed", 3: "full inflation"}


def frame_times(t: np.ndarray, spec: RenderSpec) -> np.ndarray:
    """Frame times within the trace's span, s after release."""
    t0 = t[0] if spec.start_s is None else max(spec.start_s, t[0])
    t1 = t[-1] if spec.end_s is None else min(spec.end_s, t[-1])
    if t1 <= t0:
        raise SepmjError(f"empty time window [{t0:g}, {t1:g}] s")
    n = int(np.floor((t1 - t0) * spec.fps + 1e-9)) + 1
    return t0 + np.arange(n) / spec.fps


def event_times(tr: dict, res, world: int = 0) -> dict[str, float]:
    """Times (after release) of the events, from the trace."""
    t = tr["t_s"]
    out = {"clamp release": 0.0}
    ej = np.nonzero(tr["ejected"][:, world])[0]
    if ej.size:
        out["bag ejection"] = float(t[ej[0]])
    ph = tr["phase"][:, world]
    for code, name in ((2, "line stretch"), (3, "full inflation")):
        k = np.nonzero(ph >= code)[0]
        if k.size:
            out[name] = float(t[k[0]])
    return out


class SeparationRenderer:
    """Draws frames of one traced world.

    Args:
        vehicle: the run's compiled vehicle (sepmj.sim.model.Vehicle).
        tr: the run's trace arrays (`Trace.arrays()`).
        spec: size, rate, window and camera.
    """

    def __init__(self, vehicle, tr: dict, spec: RenderSpec, world: int = 0) -> None:
        import mujoco

        self.mj = mujoco
        self.v, self.tr, self.spec, self.w = vehicle, tr, spec, world
        self.m = vehicle.model
        m = self.m
        m.vis.global_.offwidth = max(m.vis.global_.offwidth, spec.width)
        m.vis.global_.offheight = max(m.vis.global_.offheight, spec.height)
        self.d = mujoco.MjData(m)
        try:
            self.r = mujoco.Renderer(m, spec.height, spec.width)
        except Exception as e:  # noqa: BLE001 - any GL failure is the user's environment
            raise SepmjError(
                f"cannot create an OpenGL renderer "
                f"(MUJOCO_GL={os.environ.get('MUJOCO_GL', '')}): {e}"
            ) from None
        self.chute_geom = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "chute_visual")
        self.opt = mujoco.MjvOption()
        self.opt.geomgroup[:] = [1, 1, 1, 0, 0, 0]  # visual geoms; collision/sites hidden
        self.opt.tendongroup[:] = [1, 0, 0, 0, 0, 0]  # the riser; not the (group 1) spring
        self.cam = mujoco.MjvCamera()
        # smallest clearance since release, up to each trace sample
        c = np.where(tr["t_s"] > 0, tr["clearance"][:, world], np.inf)
        self.min_clear = np.minimum.accumulate(np.where(np.isfinite(c), c, np.inf))

    def _state(self, t: float) -> int:
        """Set MjData from the trace sample nearest to t; returns the sample index."""
        tr, w = self.tr, self.w
        k = int(np.clip(np.searchsorted(tr["t_s"], t - 1e-9), 0, len(tr["t_s"]) - 1))
        v, d = self.v, self.d
        for name in ("booster", "payload"):
            a = v.qpos_adr[name]
            d.qpos[a : a + 3] = tr[f"{name}_pos"][k, w]
            d.qpos[a + 3 : a + 7] = tr[f"{name}_quat"][k, w]
        a = v.qpos_adr["chute"]
        d.qpos[a : a + 3] = tr["chute_pos"][k, w] - v.model.body_pos[v.body["chute"]]
        cds = float(tr["chute_cd_s"][k, w])
        self.m.geom_size[self.chute_geom, 0] = max(0.12, np.sqrt(max(cds, 0.0) / np.pi))
        self.mj.mj_kinematics(self.m, d)
        self.mj.mj_comPos(self.m, d)
        self.mj.mj_tendon(self.m, d)
        return k

    def camera(self, k: int) -> None:
        """Chase: look at the centroid of everything released, from the side, far
        enough to keep it all in view. Side: the MJCF's fixed side camera."""
        mj, tr, w = self.mj, self.tr, self.w
        if self.spec.camera == "side":
            self.cam.type = mj.mjtCamera.mjCAMERA_FIXED
            self.cam.fixedcamid = mj.mj_name2id(self.m, mj.mjtObj.mjOBJ_CAMERA, "side")
            return
        pts = [tr["booster_pos"][k, w], tr["payload_pos"][k, w]]
        if tr["ejected"][k, w]:
            pts.append(tr["chute_pos"][k, w])
        pts = np.array(pts)
        centre = 0.5 * (pts.min(axis=0) + pts.max(axis=0))
        extent = float(np.max(np.linalg.norm(pts - centre, axis=1))) + 4.0  # stage half-lengths
        half = np.radians(self.m.vis.global_.fovy) / 2
        aspect = self.spec.width / self.spec.height
        self.cam.type = mj.mjtCamera.mjCAMERA_FREE
        self.cam.lookat[:] = centre
        self.cam.distance = 1.15 * extent / np.tan(half) / min(1.0, aspect)
        self.cam.azimuth = 90.0  # looking along +y: downrange to the right
        self.cam.elevation = -8.0

    def project(self, p: np.ndarray) -> tuple[float, float, float]:
        """Pixel (u, v) and depth of a world point for the current camera."""
        cam = self.r.scene.camera[0]
        pos, fwd, up = np.array(cam.pos), np.array(cam.forward), np.array(cam.up)
        right = np.cross(fwd, up)
        rel = p - pos
        z = float(rel @ fwd)
        if z <= 0:
            return float("nan"), float("nan"), z  # behind the camera
        # MuJoCo's frustum at the near plane: bottom/top, and the width from the aspect
        near, top, bottom = cam.frustum_near, cam.frustum_top, cam.frustum_bottom
        half_w = 0.5 * (top - bottom) * self.spec.width / self.spec.height
        x = float(rel @ right) * near / z
        y = float(rel @ up) * near / z
        u = (x + half_w) / (2 * half_w) * self.spec.width
        v = (top - y) / (top - bottom) * self.spec.height
        return u, v, z

    def frame(self, t: float, overlay: bool = True) -> np.ndarray:
        """One (H, W, 3) uint8 frame at time t (s after release)."""
        k = self._state(t)
        self.camera(k)
        self.r.update_scene(self.d, camera=self.cam, scene_option=self.opt)
        img = self.r.render()
        if overlay:
            img = self._overlay(img, k)
        return img

    def _overlay(self, img: np.ndarray, k: int) -> np.ndarray:
        from PIL import Image, ImageDraw

        tr, w = self.tr, self.w
        c = float(tr["clearance"][k, w])
        low = min(float(self.min_clear[k]), c)
        phase = int(tr["phase"][k, w])
        t = tr["t_s"][k]
        event = EVENT_NAMES.get(phase, "")
        if phase == 0:
            if t < 0:
                event = "clamped"
            elif t < 0.5 / self.spec.fps:
                event = "clamp release"
            else:
                event = "spring stroke" if tr["spring_force"][k, w] > 0 else "free flight"
        lines = [
            f"t = {tr['t_s'][k]:+.3f} s",
            f"d_rel = {tr['d_rel'][k, w]:.2f} m",
            f"clearance = {c:.3f} m (min so far {low:.3f} m)",
            f"event: {event}",
        ]
        im = Image.fromarray(img)
        dr = ImageDraw.Draw(im)
        dr.rectangle([4, 4, 300, 8 + 14 * len(lines)], fill=(0, 0, 0))
        for i, s in enumerate(lines):
            dr.text((8, 6 + 14 * i), s, fill=(255, 255, 255))
        return np.asarray(im)

    def close(self) -> None:
        self.r.close()


def write_video(path: Path, frames, fps: float, size: tuple[int, int], progress=None) -> int:
    """Encode frames (iterable of (H, W, 3) uint8) to .mp4 or .gif. Returns the count."""
    path = Path(path)
    n = 0
    if path.suffix.lower() == ".gif":
        from PIL import Image

        imgs = []
        for f in frames:
            imgs.append(Image.fromarray(f))
            n += 1
            if progress:
                progress(n)
        if not imgs:
            raise SepmjError("no frames to write")
        imgs[0].save(path, save_all=True, append_images=imgs[1:], duration=1000 / fps, loop=0)
        return n
    if path.suffix.lower() != ".mp4":
        raise SepmjError(f"{path}: the video must be .mp4 or .gif")
    import imageio_ffmpeg

    w, h = size
    gen = imageio_ffmpeg.write_frames(
        str(path),
        (w, h),
        fps=fps,
        codec="libx264",
        pix_fmt_out="yuv420p",
        macro_block_size=1,
        output_params=["-loglevel", "error"],
    )
    gen.send(None)
    try:
        for f in frames:
            gen.send(np.ascontiguousarray(f))
            n += 1
            if progress:
                progress(n)
    finally:
        gen.close()
    return n
