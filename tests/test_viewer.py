"""The recordings as a user opens them, in the real Rerun Viewer (issue #20).

`separation.rrd` (`sepmj simulate`) and `campaign.rrd` (`sepmj mc --rrd`) are
opened with `rerun --renderer vulkan` under Xvfb and driven with `rerun
viewer-mcp` (see tests/viewer_helpers.py). From the screenshots' pixels: each
stage is a solid shape in its 3D view at +0.1, +0.7 and +2.5 s, and every plot
panel has curves (or bars) in it.

Needs Xvfb and a Vulkan driver (.ci/run installs xvfb and mesa-vulkan-drivers):
skipped with the reason where they are missing, except in CI (CI=true), where
that fails. With SEPMJ_README_SHOTS=1 it also writes the README's screenshots,
docs/viewer_separation.png and docs/viewer_campaign.png (full window at +1 s).
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

from sepmj.cli.main import main
from tests.viewer_helpers import (
    CURVE_MIN_PX,
    SOLID_MIN_PX,
    Viewer,
    Xvfb,
    curve_px,
    missing_requirements,
    solid_px,
)

pytestmark = pytest.mark.slow

TIMES_S = (0.1, 0.7, 2.5)  # s after release: stacked, chute out, far apart
README_TIME_S = 1.0  # the README's screenshots: after line stretch, canopy open
DOCS = Path(__file__).resolve().parents[1] / "docs"
PLOT_CLASSES = ("TimeSeries", "BarChart")


@pytest.fixture(scope="module")
def display(tmp_path_factory):
    """An Xvfb display, or a skip (a failure in CI) saying what is missing."""
    why = missing_requirements()
    if why is not None:
        if os.environ.get("CI") == "true":
            pytest.fail(f"the viewer test must run in CI: {why}")
        pytest.skip(f"the real-viewer test needs Xvfb and Vulkan: {why}")
    with Xvfb(tmp_path_factory.mktemp("xvfb") / "xvfb.log") as x:
        yield x.display


@pytest.fixture(scope="module")
def recordings(tmp_path_factory, display) -> dict[str, Path]:
    """separation.rrd and campaign.rrd written by the commands a user runs."""
    d = tmp_path_factory.mktemp("viewer")
    assert main(["simulate", "--out", str(d / "sim"), "--quiet"]) == 0
    mc = ["mc", "--runs", "24", "--chunk-size", "24", "--out", str(d / "mc"), "--rrd"]
    assert main([*mc, "--quiet", "--no-progress"]) == 0
    return {"separation": d / "sim" / "separation.rrd", "campaign": d / "mc" / "campaign.rrd"}


def _stage_views(views: dict[str, dict]) -> dict[str, dict]:
    """stage -> the 3D view in that stage's body frame (origin .../world/<stage>)."""
    out = {}
    for v in views.values():
        for stage in ("booster", "payload"):
            if v["class"] == "3D" and v["origin"].endswith(f"world/{stage}"):
                out[stage] = v
    return out


@pytest.mark.parametrize("which", ["separation", "campaign"])
def test_recording_in_the_real_viewer(which, recordings, display, tmp_path):
    shots = tmp_path / "shots"
    shots.mkdir()
    problems = []
    with Viewer(recordings[which], display, tmp_path) as viewer:
        viewer.wait_loaded(min_views=6)
        views = viewer.views()
        stage_views = _stage_views(views)
        assert set(stage_views) == {"booster", "payload"}, sorted(views)
        for t in TIMES_S:
            viewer.set_time(t)
            for stage, v in stage_views.items():
                img = viewer.screenshot_until(
                    shots / f"{stage}_{t:g}s.png", v["view_id"],
                    lambda img, stage=stage: solid_px(img, stage) >= SOLID_MIN_PX,
                )  # fmt: skip
                px = solid_px(img, stage)
                if px < SOLID_MIN_PX:
                    problems.append(f"+{t:g} s, view '{v['name']}': {stage} solid {px} px")
        plots = [v for v in views.values() if v["class"] in PLOT_CLASSES]
        assert len(plots) >= (9 if which == "separation" else 3), sorted(views)
        for i, v in enumerate(plots):
            img = viewer.screenshot_until(
                shots / f"plot_{i}.png", v["view_id"], lambda img: curve_px(img) >= CURVE_MIN_PX
            )
            px = curve_px(img)
            if px < CURVE_MIN_PX:
                problems.append(f"plot '{v['name']}': {px} coloured px")
        viewer.set_time(README_TIME_S)
        window = viewer.screenshot(shots / f"viewer_{which}.png", max_size=1600)
        assert window.std() > 5, "the window screenshot is blank"
    if os.environ.get("SEPMJ_README_SHOTS"):
        shutil.copyfile(shots / f"viewer_{which}.png", DOCS / f"viewer_{which}.png")
    assert not problems, f"{problems}; screenshots in {shots}"
