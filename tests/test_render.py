"""Headless rendering (needs a working EGL or OSMesa, as CI has: Mesa).

MuJoCo binds its GL backend when imported, and this test process imported it
without one, so every check runs sepmj in a fresh interpreter: all but two of them
in one (`calls`), the others in their own."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from tests.conftest import sepmj_calls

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


SIZES = [
    (["--width", "321"], "even"),
    (["--width", "100000"], "width in"),
    (["--height", "8"], "height in"),
    (["--width", "0"], "width in"),
]
SMALL = ["--end", "0.2", "--fps", "10", "--width", "320", "--height", "180", "--quiet"]


def _argvs(d, campaign) -> dict[str, list[str]]:
    """The module's sepmj calls, each writing under its own folder d/KEY."""
    mc = ["render", "--from", str(campaign)]
    calls = {
        "mp4": ["render", *SHORT, "--width", "320", "--height", "180", "--fps", "20",
                "--out", str(d / "mp4" / "sep.mp4"), "--keyframes", str(d / "mp4" / "kf"),
                "--quiet"],
        "gif": ["render", *SHORT, "--width", "320", "--height", "180", "--fps", "10",
                "--end", "0.3", "--out", str(d / "gif" / "s.gif"), "--quiet"],
        "frames": ["simulate", *SHORT, "--frames", "--out", str(d / "frames" / "o"), "--quiet"],
        "sample": [*mc, "--sample", "2", *SMALL, "--out", str(d / "sample" / "v.mp4")],
        "worst": [*mc, "--worst", *SMALL, "--out", str(d / "worst" / "v.mp4")],
        "compare": [*mc, "--worst", "--compare-nominal", *SMALL[:4], "--width", "640",
                    "--height", "360", "--quiet", "--out", str(d / "compare" / "cmp.mp4")],
        # the errors after the renders
        "no_selection": [*mc, "--out", str(d / "no_selection" / "x.mp4")],
        "avi": ["render", "--out", str(d / "options" / "x.avi")],
        "compare_no_from": ["render", "--compare-nominal", "--out", str(d / "options" / "x.mp4")],
        "fps0": ["render", "--fps", "0", "--out", str(d / "options" / "x.mp4")],
    }  # fmt: skip
    for i, (size, _) in enumerate(SIZES):
        o = d / f"size{i}"
        calls[f"size{i}"] = ["render", *size, "--out", str(o / "x.mp4"),
                             "--keyframes", str(o / "kf")]  # fmt: skip
    for key, extra in (("missing", []), ("missing_compare", ["--compare-nominal"])):
        o = d / key / "o"
        calls[key] = [*mc, "--sample", "4", *extra, *SMALL, "--out", str(o / "x.mp4"),
                      "--keyframes", str(o / "kf")]  # fmt: skip
    return calls


@pytest.fixture(scope="module")
def calls(tmp_path_factory, campaign_dir):
    """Every call of this module but two (another GL backend; a script), run in ONE
    fresh interpreter (`sepmj_calls`: sepmj's main once per call, with the exit
    status, stdout and stderr of `python -m sepmj`): {KEY: (its folder, the call's
    result)}. Each call's folder exists, empty, before it runs, as a test's
    tmp_path did."""
    d = tmp_path_factory.mktemp("calls")
    argvs = _argvs(d, campaign_dir)
    for key in argvs:
        (d / key).mkdir()
    (d / "missing" / "o").mkdir()
    (d / "missing_compare" / "o").mkdir()
    e = dict(os.environ)
    e.pop("MUJOCO_GL", None)
    got = sepmj_calls(list(argvs.values()), env=e, timeout=600 * len(argvs))
    return {k: (d / k, r) for k, r in zip(argvs, got, strict=True)}


@pytest.fixture(scope="module")
def rendered(calls):
    d, (rc, _, err) = calls["mp4"]
    assert rc == 0, err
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
        booster = (r - b > 60) & (r > 120)  # the orange booster; sky is blue, ground green
        assert booster.sum() >= 3, f.name
        box = img[6:60, 8:150]
        assert (box.min(axis=2) > 200).sum() > 20  # the HUD's white text


def test_gif_output(calls):
    d, (rc, _, err) = calls["gif"]
    assert rc == 0, err
    from PIL import Image

    im = Image.open(d / "s.gif")
    assert im.n_frames == 4


def test_unloadable_gl_backend_gives_clear_error_exit_2(tmp_path):
    env = {"MUJOCO_GL": "glx"}
    os.environ.get("DISPLAY") and env.update(DISPLAY="")
    r = run(["render", *SHORT, "--out", str(tmp_path / "x.mp4")], env=env)
    assert r.returncode == 2
    assert "no headless OpenGL backend works: tried glx" in r.stderr
    assert "Traceback" not in r.stderr
    assert not (tmp_path / "x.mp4").exists()


def _one_paragraph_no_traceback(stderr: str) -> None:
    assert stderr.startswith("sepmj: error: ") and "Traceback" not in stderr
    assert stderr.strip().count("\n") == 0  # one paragraph (a single line here)


@pytest.mark.parametrize("i", range(len(SIZES)), ids=[w for _, w in SIZES])
def test_impossible_sizes_exit_2_and_write_nothing(calls, i):
    d, (rc, _, err) = calls[f"size{i}"]
    assert rc == 2 and SIZES[i][1] in err, err
    _one_paragraph_no_traceback(err)
    assert list(d.iterdir()) == []


def test_bad_render_options_exit_2(calls):
    d, (rc, _, err) = calls["avi"]
    assert rc == 2 and ".mp4 or .gif" in err
    rc, _, err = calls["compare_no_from"][1]
    assert rc == 2 and "--compare-nominal" in err and "--from" in err
    _one_paragraph_no_traceback(err)
    rc, _, err = calls["fps0"][1]
    assert rc == 2 and "--fps" in err
    assert list(d.iterdir()) == []


def test_nominal_recording_holds_the_rendered_key_frames(calls):
    import rerun as rr

    d, (rc, _, err) = calls["frames"]
    assert rc == 0, err
    rrd = d / "o" / "separation.rrd"
    times = []
    for c in rr.chunk.RrdReader(rrd).stream().to_chunks():
        if c.entity_path.lstrip("/") == "video/keyframe" and not c.is_static:
            rb = c.to_record_batch()
            times += list(rb.column("sim_time").cast("int64").to_numpy() * 1e-9)
    assert len(times) == 3  # clamp release, bag ejection, line stretch
    assert min(times) == 0.0 and max(times) == pytest.approx(0.74, abs=0.02)


@pytest.fixture(scope="module")
def campaign_dir(tmp_path_factory):
    from sepmj.uq import runner, store

    out = tmp_path_factory.mktemp("mc") / "mc"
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
    return out


def test_render_a_campaign_sample_and_the_worst(calls):
    import imageio_ffmpeg

    for key in ("sample", "worst"):
        d, (rc, _, err) = calls[key]
        assert rc == 0, err
        assert imageio_ffmpeg.count_frames_and_secs(str(d / "v.mp4"))[0] == 3
    rc, _, err = calls["no_selection"][1]
    assert rc == 2 and "--sample K or --worst" in err


def test_a_sample_that_does_not_exist_exits_2_and_writes_nothing(calls):
    for key in ("missing", "missing_compare"):
        d, (rc, _, err) = calls[key]
        assert rc == 2 and "--sample must be in [0, 3]" in err, err
        _one_paragraph_no_traceback(err)
        assert list((d / "o").iterdir()) == []


def test_compare_mode_video(calls):
    import imageio_ffmpeg

    d, (rc, _, err) = calls["compare"]
    assert rc == 0, err
    assert imageio_ffmpeg.count_frames_and_secs(str(d / "cmp.mp4"))[0] == 3


COMPARE = textwrap.dedent(
    """
    import argparse, json, sys
    import numpy as np
    from sepmj.views.video.gl import select_gl_backend
    select_gl_backend()
    from sepmj.cli.common import replay
    from sepmj.sim import engine
    from sepmj.views.video import hud, overlay
    from sepmj.views.video.compose import CompareRenderer
    from sepmj.views.video.timeline import RenderSpec

    sc, ov, k, _ = replay(argparse.Namespace(from_dir=sys.argv[1], sample=2, worst=False))
    def traced(o):
        eng = engine.Engine(sc, 1, o)
        return eng.vehicle, eng.run(trace=True).trace.arrays()
    r = CompareRenderer((*traced(ov), "SAMPLE 2"), (*traced({}), "NOMINAL"),
                        RenderSpec(1280, 720))
    t = 0.5
    img = r.frame(t).astype(int)
    lab, view = r.segmentation(t)
    out = {"halves": [], "labels": [], "label_px": [], "chart_px": []}
    for i, p in enumerate(r.panels):
        x0 = 0 if i == 0 else 1280 - p.spec.width
        half = lab[:, x0 : x0 + p.spec.width]
        out["halves"].append({b: int((half == c).sum()) for b, c in (("booster", 1),
                                                                      ("payload", 2))})
        kk = p.run.sample(t)
        out["labels"].append(overlay.hud_lines(p, kk)[0][0])
        hx, hy, hw, _ = p.layout.hud
        row = img[hy : hy + int(p.layout.font_px * 1.6), x0 + hx : x0 + hx + hw]
        out["label_px"].append([int((np.abs(row - np.array(c)) <= 40).all(-1).sum())
                                for c in (r.SAMPLE_RGB, r.NOMINAL_RGB)])
        cx, cy, cw, ch = p.layout.chart
        chart = img[cy : cy + ch, x0 + cx : x0 + cx + cw]
        out["chart_px"].append([int((np.abs(chart - np.array(c)) <= 40).all(-1).sum())
                                for c in (r.SAMPLE_RGB, r.NOMINAL_RGB)])
    print(json.dumps(out))
    """
)

LABEL_MIN_PX = 40  # the label's glyphs, in the run's colour


def test_a_compare_frame_holds_both_runs_each_labelled(campaign_dir):
    e = dict(os.environ)
    e.pop("MUJOCO_GL", None)
    r = subprocess.run(
        [sys.executable, "-c", COMPARE, str(campaign_dir)],
        capture_output=True,
        text=True,
        timeout=600,
        env=e,
    )
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout.strip().splitlines()[-1])
    for half in out["halves"]:  # each half shows both stages of its own run
        assert half["booster"] > 500 and half["payload"] > 500, half
    assert out["labels"] == ["SAMPLE 2", "NOMINAL"]
    (s_left, n_left), (s_right, n_right) = out["label_px"]
    assert s_left >= LABEL_MIN_PX and n_left < LABEL_MIN_PX / 4  # sample: its colour
    assert n_right >= LABEL_MIN_PX and s_right < LABEL_MIN_PX / 4  # nominal: the other
    for sample_px, nominal_px in out["chart_px"]:  # both charts plot both runs
        assert sample_px > 30 and nominal_px > 30
