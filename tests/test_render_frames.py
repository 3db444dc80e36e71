"""What the default video shows, counted in pixels (needs EGL or OSMesa, as CI has).

Every frame time of the default 1280x720, 30 fps paper-case video is drawn as
MuJoCo segmentation renders of the very same views (wide view and three
close-ups, overlay masked), which say for each pixel which body or extra it
shows. A few RGB frames check luminance and the strip chart. MuJoCo binds its
GL backend when imported, so the rendering runs in a fresh subprocess.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

pytestmark = pytest.mark.slow

STAGE_MIN_LENGTH_PX = 80  # the legibility bar: a stage 80 px long in some view
CANOPY_MIN_PX = 200  # the bar for the canopy from line stretch on
RISER_MIN_PX = 30  # a 3 px line over at least 10 px of its length: seen, not a stray pixel
GROUND_MIN_LUMA = 100  # Rec. 709 luma of 0-255: a mid-tone field, far from black ground
SKY_MIN_LUMA = 150  # daylight sky, light blue
COLOUR_TOL = 40  # per channel, for colours drawn by Pillow then read back (no encoding)
RGB_TIMES_S = (0.0, 0.7, 1.5, 2.5, 3.0)

SCRIPT = textwrap.dedent(
    """
    import json, sys
    import numpy as np
    from sepmj.views.video.gl import select_gl_backend
    select_gl_backend()
    from sepmj.core import scenario
    from sepmj.sim import engine
    from sepmj.views.video import scene
    from sepmj.views.video.compose import SeparationRenderer
    from sepmj.views.video.timeline import RenderSpec, frame_times, event_times

    sc = scenario.load(None, [])
    eng = engine.Engine(sc, 1)
    tr = eng.run(trace=True).trace.arrays()
    spec = RenderSpec()  # the default video
    r = SeparationRenderer(eng.vehicle, tr, spec, safe_distance_m=sc.analysis.safe_distance_m)
    extra = {n: 3 + i for i, n in enumerate(scene.EXTRAS)}

    def length_px(ys, xs):
        if len(xs) < 2:
            return 0.0
        p = np.stack([xs, ys], 1).astype(float)
        p -= p.mean(0)
        _, _, vt = np.linalg.svd(p, full_matrices=False)
        s = p @ vt[0]
        return float(s.max() - s.min() + 1)

    frames = []
    for t in frame_times(tr["t_s"], spec):
        lab, view = r.segmentation(float(t))
        k = r.run.sample(float(t))
        f = {"t": float(t), "phase": int(tr["phase"][k, 0]), "ejected": bool(tr["ejected"][k, 0])}
        for body, code in (("booster", 1), ("payload", 2)):
            f[body] = max(length_px(*np.nonzero((lab == code) & (view == v))) for v in range(4))
        for name in ("canopy", "bag", "riser", "suspension_lines"):
            f[name] = int((lab == extra[name]).sum())
        frames.append(f)
    rgb = {}
    for t in sys.argv[1:]:
        t = float(t)
        img = r.frame(t).astype(float)
        lab, view = r.segmentation(t)
        luma = img @ np.array([0.2126, 0.7152, 0.0722])
        ground = (lab == -2) & (view == 0)
        sky = (lab == 0) & (view == 0)
        x, y, w, h = r.layout.chart
        c = r.chart
        k = r.run.sample(t)
        rgb[t] = {
            "ground_px": int(ground.sum()), "ground_luma": float(luma[ground].mean()),
            "sky_px": int(sky.sum()), "sky_luma": float(luma[sky].mean()),
            "chart": img[y:y + h, x:x + w].astype(int).tolist(),
            "y_safe": c.y_safe, "x_now": float(c.X(t)), "y_now": float(c.Y(tr["d_rel"][k, 0])),
        }
    print(json.dumps({"frames": frames, "rgb": rgb, "n_times": len(frame_times(tr["t_s"], spec)),
                      "events": event_times(tr)}))
    """
)


@pytest.fixture(scope="module")
def counted():
    e = dict(os.environ)
    e.pop("MUJOCO_GL", None)
    r = subprocess.run(
        [sys.executable, "-c", SCRIPT, *map(str, RGB_TIMES_S)],
        capture_output=True,
        text=True,
        timeout=1200,
        env=e,
    )
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout.strip().splitlines()[-1])


def test_every_frame_time_of_the_default_video_is_counted(counted):
    assert counted["n_times"] == 91  # 0 to 3 s at 30 fps
    ts = [f["t"] for f in counted["frames"]]
    assert len(ts) == 91 and ts[0] == 0.0 and ts[-1] == pytest.approx(3.0)


def test_each_stage_is_80_px_long_in_some_view_in_every_frame(counted):
    for f in counted["frames"]:
        for body in ("booster", "payload"):
            assert f[body] >= STAGE_MIN_LENGTH_PX, (f["t"], body, f[body])


def test_canopy_from_line_stretch_on_and_bag_before(counted):
    stretched = [f for f in counted["frames"] if f["phase"] >= 2]
    assert stretched and stretched[0]["t"] == pytest.approx(
        counted["events"]["line stretch"], abs=1 / 30
    )
    for f in stretched:
        assert f["canopy"] >= CANOPY_MIN_PX, (f["t"], f["canopy"])
        assert f["suspension_lines"] > 0 and f["bag"] == 0, f["t"]
    t_ej = counted["events"]["bag ejection"]
    for f in counted["frames"]:
        if f["ejected"] and f["phase"] < 2 and f["t"] > t_ej + 1e-9:
            assert f["bag"] > 0 and f["canopy"] == 0, f["t"]
        if f["t"] <= t_ej + 1e-9:  # stowed, or at the ejection instant still at its stowage
            assert f["bag"] == f["canopy"] == f["riser"] == 0, f["t"]  # inside the payload


def test_riser_visible_from_bag_ejection_on(counted):
    # from the first frame after the ejection instant: at that instant the bag is still
    # at its stowage point inside the payload, and so is the riser
    t_ej = counted["events"]["bag ejection"]
    out = [f for f in counted["frames"] if f["t"] > t_ej + 1e-9]
    assert out and out[0]["t"] <= t_ej + 1 / 30 + 1e-9
    for f in out:
        assert f["riser"] >= RISER_MIN_PX, (f["t"], f["riser"])


def test_ground_and_sky_are_daylight_not_dark(counted):
    for t, f in counted["rgb"].items():
        assert f["ground_px"] > 50_000, t  # the ground is a large part of the wide view
        assert f["ground_luma"] >= GROUND_MIN_LUMA, (t, f["ground_luma"])
        assert f["sky_px"] > 5_000, t
        assert f["sky_luma"] >= SKY_MIN_LUMA, (t, f["sky_luma"])


def _near(img: np.ndarray, rgb) -> np.ndarray:
    return (np.abs(img - np.array(rgb)) <= COLOUR_TOL).all(axis=-1)


def test_strip_chart_has_the_safe_line_and_d_rel_up_to_now(counted):
    from sepmj.views.video import hud

    last_x = []
    for t, f in sorted(counted["rgb"].items(), key=lambda kv: float(kv[0])):
        chart = np.array(f["chart"])
        safe = _near(chart, hud.SAFE_RGB)
        row = int(round(f["y_safe"]))
        assert safe[row - 1 : row + 2].any(axis=0).sum() > 0.4 * chart.shape[1], t  # dashed
        curve = _near(chart, hud.CURVE_RGB)
        if float(t) == 0.0:
            continue  # one point: nothing drawn yet
        ys, xs = np.nonzero(curve)
        assert xs.max() == pytest.approx(f["x_now"], abs=6), t  # drawn up to now, no further
        tip = ys[xs >= xs.max() - 2]
        assert np.abs(tip - f["y_now"]).min() <= 5, t  # and at today's d_rel
        last_x.append(xs.max())
    assert last_x == sorted(last_x) and last_x[0] < last_x[-1]
