"""A headless MP4 of a separation of any number of bodies.

`render_vehicle_video` draws the vehicle's own MjModel (visual geom groups 0..2;
the collision geoms, group 3, are hidden) with `mujoco.Renderer`, posed at each
frame's trace sample (`sepmj.views.vehicle.place`), from a camera that frames
every body of the listed pairs (`framing.wide_views`: the look-at follows their
centre, the distance follows their spread, smoothed), with a 2-D overlay: the
time, the latest event, each pair's d_rel and clearance, each body's name (and
a ring about a body too small to see), and a scale bar.

MuJoCo binds its GL backend when it is imported. When this process has bound a
headless one (MUJOCO_GL=egl or osmesa before `import mujoco`), the frames are
rendered here; otherwise in a fresh Python (`python -m sepmj.views.vehicle_video`),
which picks EGL and then OSMesa (`sepmj.views.video.gl.select_gl_backend`) and
says which system package is missing if neither works.
"""

from __future__ import annotations

import copy
import json
import os
import subprocess
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from sepmj.core.errors import SepmjError
from sepmj.views.vehicle import Pair, body_ids, body_radius_m, check_trace, place, rgb
from sepmj.views.video import framing, hud
from sepmj.views.video.encode import write_video
from sepmj.views.video.gl import GL_PACKAGES
from sepmj.views.video.overlay import Canvas
from sepmj.views.video.timeline import RenderSpec, frame_times

if TYPE_CHECKING:
    import mujoco

__all__ = ["BG_RGB", "camera_views", "frame_samples", "key_frames", "render_vehicle_video"]

BG_RGB = (34, 40, 52)  # the background, where no geom is drawn (GL clears to black)
HEADLESS = ("egl", "osmesa")
MIN_SPAN_RADII = 4.0  # the view is never narrower than 4 body radii
MARKER_BELOW_PX = 6.0  # a body drawn smaller than this radius gets a ring about its CG
MARKER_RADIUS_PX = 11


def font_px(height: int) -> int:
    """The overlay's text size, px."""
    return max(10, int(round(height / 36)))


def panel_height(height: int, n_pairs: int) -> int:
    """Height of the overlay's text panel, top left, px: time, event, a line per pair."""
    return int(font_px(height) * 1.3 * (2 + n_pairs) + 12)


def _dt(t: np.ndarray) -> float:
    return float(np.median(np.diff(t))) if len(t) > 1 else 1.0


def _framed(bodies: Sequence[str], pairs: Sequence[Pair]) -> list[int]:
    """Indices of the bodies the camera frames: those of the pairs (all, if none)."""
    named = {b for _, a, c in pairs for b in (a, c)}
    return [i for i, b in enumerate(bodies) if b in named or not pairs]


def camera_views(
    model: mujoco.MjModel,
    bodies: Sequence[str],
    pairs: Sequence[Pair],
    trace: dict,
    width: int,
    height: int,
) -> list[framing.View]:
    """The camera at every trace sample (T views): every body of the pairs in the
    part of the frame the text panel leaves free, a body radius beyond each CG."""
    tr = check_trace(bodies, pairs, trace)
    ids = body_ids(model, bodies)
    keep = _framed(bodies, pairs)
    radius = max([body_radius_m(model, ids[i]) for i in keep] + [0.5])
    top = min(panel_height(height, len(pairs)) / height + 0.02, 0.45)
    return framing.wide_views(
        tr["pos_m"][:, keep],
        width / height,
        float(model.vis.global_.fovy),
        (0.04, top, 0.92, 0.88),  # room for the names, right and below
        _dt(tr["t_s"]),
        margin_m=radius,
        min_span_m=MIN_SPAN_RADII * radius,
    )


def frame_samples(t: np.ndarray, spec: RenderSpec) -> tuple[np.ndarray, np.ndarray]:
    """Frame times (F,) s, and the trace sample each shows: the first at or after."""
    times = frame_times(np.asarray(t, dtype=float), spec)
    k = np.clip(np.searchsorted(t, times - 1e-9), 0, len(t) - 1)
    return times, k


class VehicleRenderer:
    """Frames of one separation; needs this process's GL backend to be headless.

    Args: as `render_vehicle_video`, and spec the size, rate and window.
    """

    def __init__(self, model, bodies, pairs, trace, events, spec: RenderSpec) -> None:
        import mujoco

        self.mj = mujoco
        self.tr = check_trace(bodies, pairs, trace)
        self.bodies, self.pairs, self.spec = tuple(bodies), tuple(pairs), spec
        self.events = sorted((float(t), str(s)) for t, s in events)
        m = copy.deepcopy(model)  # the caller's model keeps its offscreen size
        m.vis.global_.offwidth = max(int(m.vis.global_.offwidth), spec.width)
        m.vis.global_.offheight = max(int(m.vis.global_.offheight), spec.height)
        self.m, self.d = m, mujoco.MjData(m)
        self.ids = body_ids(m, bodies)
        self.radius_m = [body_radius_m(m, b) for b in self.ids]
        self.fovy = float(m.vis.global_.fovy)
        self.views = camera_views(m, bodies, pairs, trace, spec.width, spec.height)
        self.opt = mujoco.MjvOption()
        self.opt.geomgroup[:] = [1, 1, 1, 0, 0, 0]  # visual groups; collision is group 3
        self.cam = mujoco.MjvCamera()
        try:
            self.r = mujoco.Renderer(m, spec.height, spec.width)
        except Exception as e:  # noqa: BLE001 - any GL failure is the user's environment
            gl = os.environ.get("MUJOCO_GL", "")
            hint = GL_PACKAGES.get(gl, "; ".join(GL_PACKAGES.values()))
            raise SepmjError(
                f"cannot create an OpenGL renderer (MUJOCO_GL={gl}): {e}. It needs {hint}"
            ) from None

    def frame(self, k: int) -> np.ndarray:
        """The (H, W, 3) uint8 frame of trace sample k, overlay included."""
        tr = self.tr
        place(self.m, self.d, self.ids, tr["pos_m"][k], tr["quat_wxyz"][k])
        view = self.views[k]
        view.apply(self.cam)
        self.r.update_scene(self.d, camera=self.cam, scene_option=self.opt)
        img = self.r.render()
        bg = (img[..., 0] | img[..., 1] | img[..., 2]) == 0
        img[bg] = BG_RGB
        return self._overlay(img, k, view)

    def _overlay(self, img: np.ndarray, k: int, view: framing.View) -> np.ndarray:
        spec, tr = self.spec, self.tr
        w, h, px = spec.width, spec.height, font_px(spec.height)
        cv = Canvas(img, (w, h))
        t = float(tr["t_s"][k])
        past = [e for e in self.events if e[0] <= t + 1e-9]
        lines = [(f"t = {t:+.3f} s", hud.TEXT_RGB)]
        lines.append((f"{past[-1][1]} ({past[-1][0]:+.3f} s)" if past else "", hud.AXIS_RGB))
        for j, (name, _, _) in enumerate(self.pairs):
            d, c = tr["d_rel_m"][k, j], tr["clearance_m"][k, j]
            clear = f"{c:.3f} m" if np.isfinite(c) and abs(c) < 1e6 else "far"
            lines.append((f"{name}: d_rel {d:.2f} m, clearance {clear}", rgb(j)))
        width_px = max(int(hud.font(px).getlength(s)) for s, _ in lines) + 16
        cv.panel((0, 0, min(width_px, w), panel_height(h, len(self.pairs))))
        for i, (s, colour) in enumerate(lines):
            cv.text((8, 6 + int(i * px * 1.3)), s, colour, px)
        u, v = framing.project_view(view, self.tr["pos_m"][k], w, h, self.fovy)
        small = max(10, px - 3)
        ppm = framing.px_per_m(view.distance_m, h, self.fovy)
        for i, body in enumerate(self.bodies):
            if np.isfinite(u[i]) and 0 <= u[i] < w and 0 <= v[i] < h:
                if self.radius_m[i] * ppm < MARKER_BELOW_PX:  # too small to see: a ring
                    cv.marker((float(u[i]), float(v[i])), rgb(i), MARKER_RADIUS_PX)
                dv = 8 if i % 2 == 0 else -8 - small  # below, above: neighbours' names apart
                cv.text((float(u[i]) + 12, float(v[i]) + dv), body, hud.TEXT_RGB, small, True)
        hud.scale_bar(cv.dr, (10, h - 10), ppm, w // 4, small)
        out, _ = cv.result()
        return out

    def close(self) -> None:
        self.r.close()


def _render_here(path: Path, model, bodies, pairs, trace, events, spec: RenderSpec) -> int:
    """Render and encode in this process; returns the frame count."""
    r = VehicleRenderer(model, bodies, pairs, trace, events, spec)
    try:
        _, ks = frame_samples(r.tr["t_s"], spec)
        return write_video(path, (r.frame(int(k)) for k in ks), spec.fps, (spec.width, spec.height))
    finally:
        r.close()


def key_frames(
    model, bodies, pairs, trace, events, width: int = 640, height: int = 360
) -> list[tuple[float, np.ndarray]]:
    """One rendered frame per event (its time s, (H, W, 3) uint8), at the first trace
    sample at or after it; events on the same sample share one. Renders in this
    process, whose GL backend must be headless (`sepmj.views.video.gl`)."""
    spec = RenderSpec(width=width, height=height)
    r = VehicleRenderer(model, bodies, pairs, trace, events, spec)
    try:
        t = r.tr["t_s"]
        ks = sorted({int(min(np.searchsorted(t, e - 1e-9), len(t) - 1)) for e, _ in r.events})
        return [(float(t[k]), r.frame(k)) for k in ks]
    finally:
        r.close()


def _bound_backend() -> str:
    """The GL backend MuJoCo bound in this process ("" if none is headless or known)."""
    from mujoco import gl_context

    module = getattr(getattr(gl_context, "GLContext", None), "__module__", "") or ""
    return next((b for b in HEADLESS if module.startswith(f"mujoco.{b}")), "")


def render_vehicle_video(
    path: str | Path,
    model: mujoco.MjModel,
    bodies: Sequence[str],
    pairs: Sequence[Pair],
    trace: dict,
    events: Sequence[tuple[float, str]],
    *,
    fps: float = 30,
    width: int = 960,
    height: int = 540,
    duration_s: float | None = None,
) -> Path:
    """Render the separation to an MP4 (or, by the suffix, a GIF).

    Args:
        path: the video file (.mp4 or .gif; its folder is created).
        model, bodies, pairs, trace, events: see `sepmj.views.vehicle`.
        fps: frames per second of trace time.
        width, height: frame size, px (even, at least 320 x 180).
        duration_s: trace time shown from the first sample, s (None: all of it).

    Returns:
        The path written: floor(duration * fps) + 1 frames.

    Raises:
        SepmjError: no headless OpenGL backend works (the message says which
            package provides one), or the size, rate or window cannot be rendered.
        ValueError: the trace disagrees with the bodies and pairs.
    """
    path = Path(path)
    if path.suffix.lower() not in (".mp4", ".gif"):
        raise SepmjError(f"{path}: the video must be .mp4 or .gif")
    tr = check_trace(bodies, pairs, trace)
    body_ids(model, bodies)
    t0 = float(tr["t_s"][0])
    spec = RenderSpec(
        width=width,
        height=height,
        fps=float(fps),
        end_s=None if duration_s is None else t0 + float(duration_s),
    )
    spec.check()
    path.parent.mkdir(parents=True, exist_ok=True)
    if _bound_backend():
        _render_here(path, model, bodies, pairs, tr, events, spec)
        return path
    import mujoco

    with tempfile.TemporaryDirectory(prefix="sepmj-video-") as tmp:
        job = Path(tmp)
        mujoco.mj_saveModel(model, str(job / "model.mjb"), None)
        np.savez(job / "trace.npz", **tr)
        (job / "job.json").write_text(
            json.dumps(
                {
                    "path": str(path.resolve()),
                    "bodies": list(bodies),
                    "pairs": [list(p) for p in pairs],
                    "events": [[float(t), str(s)] for t, s in events],
                    "spec": [spec.width, spec.height, spec.fps, spec.end_s],
                }
            )
        )
        proc = subprocess.run(
            [sys.executable, "-m", "sepmj.views.vehicle_video", str(job)],
            capture_output=True,
            text=True,
            env=dict(os.environ),
        )
    if proc.returncode != 0:
        lines = proc.stderr.strip().splitlines() or ["no message"]
        raise SepmjError(f"the video renderer failed: {lines[-1]}")
    return path


def _worker(job: Path) -> None:
    """Render the job a parent `render_vehicle_video` wrote: GL first, then MuJoCo."""
    from sepmj.views.video.gl import select_gl_backend

    select_gl_backend()
    import mujoco

    spec_json = json.loads((job / "job.json").read_text())
    model = mujoco.MjModel.from_binary_path(str(job / "model.mjb"))
    with np.load(job / "trace.npz") as f:
        trace = {k: f[k] for k in f.files}
    w, h, fps, end_s = spec_json["spec"]
    _render_here(
        Path(spec_json["path"]),
        model,
        spec_json["bodies"],
        [tuple(p) for p in spec_json["pairs"]],
        trace,
        [tuple(e) for e in spec_json["events"]],
        RenderSpec(width=w, height=h, fps=fps, end_s=end_s),
    )


if __name__ == "__main__":
    try:
        _worker(Path(sys.argv[1]))
    except SepmjError as e:
        print(f"error: {e}", file=sys.stderr)
        sys.exit(2)
