"""Options that a vehicle scenario took and ignored (issue #30, point 5).

`simulate --frames` and `--save` wrote nothing on a vehicle; `sepmj record` of
a vehicle campaign stopped with KeyError 'grid'; `simulate --from MC --worst`
chose without saying by what; a `--set` that moves `paper-vehicle` to the
general engine did so without a word (only `sweep` said it).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest

from sepmj.cli.main import main
from tests.conftest import sepmj_calls
from tests.rrd_helpers import assert_verifies, chunks


def _sets(*items: str) -> list[str]:
    return [a for s in items for a in ("--set", s)]


SHORT = _sets("analysis.end_after_release_s=1.0", "analysis.times_after_release_s=[0.5, 1.0]")
PV_SHORT = _sets("analysis.end_after_release_s=0.6", "analysis.times_after_release_s=[0.3, 0.6]")
# What the two-stage engine cannot fly: a drag coefficient on the booster's aero.
MOVES_ENGINE = ["--set", "bodies.booster.aero.cd=0.4"]
PAIR = "stage1-stage2"


@pytest.fixture(scope="module")
def campaign(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("vmc") / "mc"
    argv = ["mc", "staging", *SHORT, "--runs", "4", "--chunk-size", "2", "--threads", "1"]
    assert main([*argv, "--out", str(out), "--quiet"]) == 0
    return out


def test_frames_and_save_on_a_vehicle(tmp_path):
    """--frames logs a rendered key frame per event into the vehicle's recording
    (as the paper format's `video/keyframe`); --save copies the recording."""
    e = dict(os.environ)
    e.pop("MUJOCO_GL", None)
    save = tmp_path / "copy" / "sep.rrd"
    sim = ["simulate", "staging", *SHORT, "--quiet", "--out"]
    f, s = str(tmp_path / "f"), str(tmp_path / "s")
    argv = [[*sim, f, "--frames"], [*sim, s, "--save", str(save)]]
    (rc_f, _, err_f), (rc_s, _, err_s) = sepmj_calls(argv, env=e)
    assert rc_f == 0, err_f
    rrd = tmp_path / "f" / "separation.rrd"
    assert_verifies(rrd)
    frames = chunks(rrd)["video/keyframe"]
    assert sum(c.num_rows for c in frames) >= 1
    assert rc_s == 0, err_s
    assert save.read_bytes() == (tmp_path / "s" / "separation.rrd").read_bytes()


def test_record_of_a_vehicle_campaign(campaign, tmp_path):
    out = tmp_path / "c.rrd"
    assert main(["record", str(campaign), "--out", str(out), "--quiet"]) == 0
    assert_verifies(out)
    c = chunks(out)
    for t in ("0.5", "1"):
        assert f"histograms/{PAIR}/d_rel_at_{t}s" in c
    assert f"histograms/{PAIR}/min_clearance" in c
    assert "worst" in c and "summary" in c
    assert any(k.startswith("worst/world/bodies/stage2") for k in c)


def test_record_refuses_trajectories_on_a_vehicle(campaign, tmp_path, capsys):
    out = tmp_path / "c.rrd"
    assert main(["record", str(campaign), "--out", str(out), "--trajectories", "5"]) == 2
    assert "vehicle campaign" in capsys.readouterr().err and not out.exists()


def test_mc_rrd_on_a_vehicle(tmp_path):
    out = tmp_path / "mc"
    argv = ["mc", "staging", *SHORT, "--runs", "2", "--chunk-size", "2", "--threads", "1"]
    assert main([*argv, "--out", str(out), "--rrd", "--quiet"]) == 0
    assert_verifies(out / "campaign.rrd")


def test_worst_sample_excludes_failures_and_counts_ties():
    from sepmj.views.vcampaign_record import WORST_BY, worst_sample

    table = {
        "index": np.arange(5),
        "failed": np.array([False, True, False, False, False]),
        WORST_BY: np.array([0.3, 0.01, 0.2, 0.2, 0.5]),
    }
    w = worst_sample(table)
    assert (w.index, w.clearance_m, w.failed_excluded, w.ties) == (2, 0.2, 1, 2)
    assert worst_sample({**table, "failed": np.ones(5, bool)}) is None


def test_simulate_worst_says_what_chose_it(campaign, tmp_path, capsys):
    from sepmj.views.vcampaign_record import WORST_BY, worst_sample

    out = tmp_path / "w"
    assert main(["simulate", "--from", str(campaign), "--worst", "--out", str(out), "--quiet"]) == 0
    s = json.loads((out / "summary.json").read_text())
    with np.load(campaign / "samples.npz") as z:
        table = {k: z[k] for k in z.files}
    w = worst_sample(table)
    assert s["replay"]["sample"] == w.index
    assert s["replay"]["worst"] == w.as_dict()
    assert s["replay"]["worst"]["chosen_by"] == WORST_BY
    err = capsys.readouterr().err
    assert ("share the smallest" in err) == (w.ties > 1)


def test_a_set_that_moves_the_engine_says_so(tmp_path, capsys):
    a, b = tmp_path / "a", tmp_path / "b"
    assert main(["simulate", "paper-vehicle", *PV_SHORT, "--out", str(a), "--quiet"]) == 0
    assert "note:" not in capsys.readouterr().err
    sa = json.loads((a / "summary.json").read_text())
    assert sa["engine"] == "two-stage" and "engine_note" not in sa
    argv = ["simulate", "paper-vehicle", *PV_SHORT, *MOVES_ENGINE, "--out", str(b), "--quiet"]
    assert main(argv) == 0
    err = capsys.readouterr().err
    assert "note: this run is flown by the general engine" in err and "two-stage" in err
    sb = json.loads((b / "summary.json").read_text())
    assert sb["engine"] == "general" and "general engine" in sb["engine_note"]


@pytest.mark.parametrize("command", ["fosm", "mc", "reliability", "sensitivity", "render"])
def test_every_command_says_the_engine_moved(command, tmp_path, capsys):
    """The notice comes before any work (these then stop on paper-vehicle's
    dispersed safe distance, which the general engine cannot vary, or run)."""
    extra = {
        "mc": ["--runs", "2", "--chunk-size", "2", "--threads", "1"],
        "reliability": ["--event", "d_rel@0.6<safe"],
        "sensitivity": ["--runs", "16"],
        "render": ["--width", "320", "--height", "180"],
    }.get(command, [])
    out = tmp_path / ("o.mp4" if command == "render" else "o")
    main([command, "paper-vehicle", *PV_SHORT, *MOVES_ENGINE, *extra, "--out", str(out), "--quiet"])
    assert "note: this run is flown by the general engine" in capsys.readouterr().err


@pytest.mark.parametrize(
    "extra",
    [
        ["--connect"],
        ["--connect", "--url", "rerun+http://127.0.0.1:1/proxy"],
        ["--spawn"],
        ["--serve"],
    ],  # noqa: E501
)
def test_live_options_reach_the_viewer_on_a_vehicle(extra, tmp_path, monkeypatch):
    """The vehicle run hands its live options to the same sinks and finish as the
    paper format's (`sepmj.views.live`, tests/test_live.py); here they are stubbed,
    so that no viewer starts."""
    from sepmj.views import live

    seen = {}
    monkeypatch.setattr(live, "live_sinks", lambda args: seen.setdefault("sinks", args) and [])
    monkeypatch.setattr(live, "finish", lambda args, path, sinks: seen.setdefault("path", path))
    out = tmp_path / "o"
    assert main(["simulate", "staging", *SHORT, *extra, "--out", str(out), "--quiet"]) == 0
    args = seen["sinks"]
    assert all(getattr(args, o.lstrip("-")) for o in extra if o.startswith("--"))
    assert seen["path"] == out / "separation.rrd" and seen["path"].exists()


def test_stdout_carries_a_vehicles_recording(tmp_path):
    import subprocess
    import sys

    out = tmp_path / "o"
    argv = ["simulate", "staging", *SHORT, "--out", str(out), "--stdout"]
    proc = subprocess.run([sys.executable, "-m", "sepmj", *argv], capture_output=True, timeout=600)
    assert proc.returncode == 0, proc.stderr.decode()
    assert proc.stdout == (out / "separation.rrd").read_bytes()
    assert b"wrote" in proc.stderr  # the summary went to stderr
