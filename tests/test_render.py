"""Headless rendering (needs a working EGL or OSMesa, as CI has: Mesa).

MuJoCo binds its GL backend when imported, and this test process imported it
without one, so every check runs sepmj in a fresh subprocess."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

pytestmark = pytest.mark.slow

SHORT = [
    "--set",
    "analysis.end_after_release_s=1.0",
    "--set",
    "analysis.times_after_release_s=[0.6, 1.0]",
]


def run(args, env=None, **kw):
    e = dict(os.environ)
    e.pop("MUJOCO_GL", None)
    e.update(env or {})
    return subprocess.run(
        [sys.executable, "-m", "sepmj", *args],
        capture_output=True,
        text=True,
        timeout=600,
        env=e,
        **kw,
    )


@pytest.fixture(scope="module")
def rendered(tmp_path_factory):
    d = tmp_path_factory.mktemp("render")
    r = run(
        [
            "render",
            *SHORT,
            "--width",
            "320",
            "--height",
            "180",
            "--fps",
            "20",
            "--out",
            str(d / "sep.mp4"),
            "--keyframes",
            str(d / "kf"),
            "--quiet",
        ]
    )
    assert r.returncode == 0, r.stderr
    return d


def test_mp4_frame_count_and_duration_from_the_encoders_probe(rendered):
    import imageio_ffmpeg

    frames, secs = imageio_ffmpeg.count_frames_and_secs(str(rendered / "sep.mp4"))
    assert frames == 21  # t = 0, 0.05, ..., 1.0 s at 20 fps
    assert secs == pytest.approx(21 / 20, abs=0.06)


def test_keyframes_one_per_event_and_not_blank(rendered):
    from PIL import Image

    files = sorted((rendered / "kf").glob("*.png"))
    names = [f.stem.split("_", 1)[1] for f in files]
    assert names == ["clamp_release", "bag_ejection", "line_stretch"]
    for f in files:
        img = np.asarray(Image.open(f)).astype(float)
        assert img.shape == (180, 320, 3)
        assert img.std() > 10  # sky, ground, bodies and overlay: not a flat image
        r, b = img[..., 0], img[..., 2]
        booster = (r - b > 60) & (r > 80)  # the orange booster; sky is blue, ground dark green
        assert booster.sum() >= 3, f.name
        box = img[6:60, 8:200]
        assert (box.min(axis=2) > 200).sum() > 20  # the overlay's white text


PROJECT = textwrap.dedent(
    """
    import json, sys
    from sepmj.views.render import select_gl_backend, RenderSpec, SeparationRenderer, event_times
    select_gl_backend()
    from sepmj.sim import engine
    from sepmj.core import scenario
    sc = scenario.load(None, sys.argv[1:])
    eng = engine.Engine(sc, 1)
    res = eng.run(trace=True)
    tr = res.trace.arrays()
    out = {}
    for cam in ("chase", "side"):
        r = SeparationRenderer(eng.vehicle, tr, RenderSpec(320, 180, 20.0, camera=cam))
        for name, t in event_times(tr, res).items():
            r.frame(t)
            k = r._state(t)
            out[f"{cam}/{name}"] = [
                r.project(tr[f"{b}_pos"][k, 0]) for b in ("booster", "payload")
            ]
        r.close()
    print(json.dumps(out))
    """
)


def test_both_stages_inside_the_frame_at_every_event(tmp_path):
    sets = [s for s in SHORT if s != "--set"]
    e = dict(os.environ)
    e.pop("MUJOCO_GL", None)
    r = subprocess.run(
        [sys.executable, "-c", PROJECT, *sets], capture_output=True, text=True, timeout=600, env=e
    )
    assert r.returncode == 0, r.stderr
    proj = json.loads(r.stdout.strip().splitlines()[-1])
    assert any(k.startswith("chase/line stretch") for k in proj)
    for key, pts in proj.items():
        if key.startswith("side/"):
            continue  # the fixed side camera may lose the stages; the chase camera may not
        for u, v, z in pts:
            assert z > 0 and 0 <= u <= 320 and 0 <= v <= 180, (key, u, v)


def test_gif_output(tmp_path):
    r = run(
        [
            "render",
            *SHORT,
            "--width",
            "160",
            "--height",
            "90",
            "--fps",
            "10",
            "--end",
            "0.3",
            "--out",
            str(tmp_path / "s.gif"),
            "--quiet",
        ]
    )
    assert r.returncode == 0, r.stderr
    from PIL import Image

    im = Image.open(tmp_path / "s.gif")
    assert im.n_frames == 4


def test_unloadable_gl_backend_gives_clear_error_exit_2(tmp_path):
    env = {"MUJOCO_GL": "glx"}
    os.environ.get("DISPLAY") and env.update(DISPLAY="")
    r = run(["render", *SHORT, "--out", str(tmp_path / "x.mp4")], env=env)
    assert r.returncode == 2
    assert "no headless OpenGL backend works: tried glx" in r.stderr
    assert "Traceback" not in r.stderr
    assert not (tmp_path / "x.mp4").exists()


def test_bad_render_options_exit_2(tmp_path):
    r = run(["render", "--width", "321", "--out", str(tmp_path / "x.mp4")])
    assert r.returncode == 2 and "even" in r.stderr
    r = run(["render", "--out", str(tmp_path / "x.avi")])
    assert r.returncode == 2 and ".mp4 or .gif" in r.stderr


def test_nominal_recording_holds_the_rendered_key_frames(tmp_path):
    import rerun as rr

    r = run(["simulate", *SHORT, "--frames", "--out", str(tmp_path / "o"), "--quiet"])
    assert r.returncode == 0, r.stderr
    rrd = tmp_path / "o" / "separation.rrd"
    times = []
    for c in rr.chunk.RrdReader(rrd).stream().to_chunks():
        if c.entity_path.lstrip("/") == "video/keyframe" and not c.is_static:
            rb = c.to_record_batch()
            times += list(rb.column("sim_time").cast("int64").to_numpy() * 1e-9)
    assert len(times) == 3  # clamp release, bag ejection, line stretch
    assert min(times) == 0.0 and max(times) == pytest.approx(0.74, abs=0.02)


def test_render_a_campaign_sample_and_the_worst(tmp_path):
    from sepmj.uq import runner, store

    out = tmp_path / "mc"
    store.prepare(
        out,
        None,
        ["analysis.end_after_release_s=0.6", "analysis.times_after_release_s=[0.3, 0.6]"],
        "mc",
        4,
        1,
        2,
    )
    assert runner.run_mc(out, threads=1, progress=False)
    for sel in (["--sample", "2"], ["--worst"]):
        v = tmp_path / f"v{sel[0]}.mp4"
        r = run(
            [
                "render",
                "--from",
                str(out),
                *sel,
                "--end",
                "0.2",
                "--fps",
                "10",
                "--width",
                "160",
                "--height",
                "90",
                "--out",
                str(v),
                "--quiet",
            ]
        )
        assert r.returncode == 0, r.stderr
        import imageio_ffmpeg

        assert imageio_ffmpeg.count_frames_and_secs(str(v))[0] == 3
    r = run(["render", "--from", str(out), "--out", str(tmp_path / "x.mp4")])
    assert r.returncode == 2 and "--sample K or --worst" in r.stderr
