"""EVENT strings, their limit states, and the reliability command end to end."""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest

from sepmj.cli.main import main
from sepmj.core.errors import SepmjError
from sepmj.uq import events, uncertainty

# The paper case cut to +0.6 s: the FORM search of d_rel@0.6<safe in a few batches.
SHORT = [
    "--set",
    "analysis.times_after_release_s=[0.6]",
    "--set",
    "analysis.end_after_release_s=0.6",
]


@pytest.fixture(scope="module")
def paper_params(paper):
    return uncertainty.resolve(paper)


def test_parse_events(paper, paper_params):
    e = events.parse_event("d_rel@3<safe", paper, paper_params)
    paths = [q.path for q in paper_params]
    assert (e.output, e.quantity.index, e.below) == ("d_rel", 1, True)
    assert e.threshold_param == paths.index("analysis.safe_distance_m")
    e = events.parse_event(" d_rel @ 0.6 < 20 ", paper, paper_params)
    assert (e.quantity.index, e.threshold, e.threshold_param) == (0, 20.0, None)
    e = events.parse_event("rel_z@3>1.5", paper, paper_params)
    assert (e.output, e.below, e.threshold) == ("rel_z", False, 1.5)
    e = events.parse_event("recontact", paper, paper_params)
    assert e.threshold > paper.analysis.recontact_threshold_m == 0.0  # the next float up
    # a fixed safe distance when it is not dispersed
    fixed = [q for q in paper_params if q.path != "analysis.safe_distance_m"]
    e = events.parse_event("d_rel@3<safe", paper, fixed)
    assert e.threshold_param is None and e.threshold == paper.analysis.safe_distance_m


@pytest.mark.parametrize(
    ("text", "msg"),
    [
        ("speed@3<safe", "unknown quantity 'speed'"),
        ("d_rel@2<safe", "not an analysis time"),
        ("d_rel@x<safe", "is not a finite number"),
        ("d_rel@3<far", "neither a finite number"),
        ("d_rel@3<inf", "neither a finite number"),
        ("d_rel<safe", "d_rel needs @T"),
        ("clash", "is not QUANTITY<THRESHOLD"),
        ("rel_angle@3<safe", "'safe' is a distance"),
        ("min_clearance@0.1..3<0.05", "not a declared window"),
        ("min_clearance@0.1<0.05", "a window is T0..T1"),
        ("t_reach@20>1", "not a declared reach distance"),
    ],
)
def test_bad_events_raise_one_sentence(paper, paper_params, text, msg):
    with pytest.raises(SepmjError, match=msg):
        events.parse_event(text, paper, paper_params)


def test_margin_signs_thresholds_and_failures(paper, paper_params):
    res = SimpleNamespace(
        d_rel_m=np.array([[10.0, 30.0], [20.0, 12.0], [1.0, 1.0]]),
        rel_pos_m=np.zeros((3, 2, 3)) + np.array([0.0, 0.0, 2.0]),
        min_clearance_after_stroke_m=np.array([0.5, -0.01, 0.2]),
        min_clearance_m=np.array([0.5, 0.0, 0.2]),
        failed=np.array([False, False, True]),
    )
    x = np.tile([q.nominal for q in paper_params], (3, 1))
    k = [q.path for q in paper_params].index("analysis.safe_distance_m")
    x[:, k] = [15.0, 13.0, 15.0]
    g = events.margin(events.parse_event("d_rel@3<safe", paper, paper_params), res, x)
    assert g[:2] == pytest.approx([15.0, -1.0]) and np.isnan(g[2])
    g = events.margin(events.parse_event("d_rel@0.6<20", paper, paper_params), res, x)
    assert g[:2] == pytest.approx([-10.0, 0.0])
    g = events.margin(events.parse_event("rel_z@3>1.5", paper, paper_params), res, x)
    assert g[:2] == pytest.approx([-0.5, -0.5])
    g = events.margin(events.parse_event("recontact", paper, paper_params), res, x)
    # recontact is min_clearance AT or below the threshold (0): the touching world fails
    assert g[0] == pytest.approx(0.5) and g[1] < 0


def test_reliability_command_writes_json(tmp_path, paper):
    out = tmp_path / "rel"
    argv = ["reliability", "--event", "d_rel@0.6<safe", "--method", "is", "--runs", "16"]
    assert main([*argv, *SHORT, "--out", str(out), "--quiet"]) == 0
    r = json.loads((out / "reliability.json").read_text())
    for key in ("event", "method", "p", "ci95", "cov", "beta", "design_point", "alpha"):
        assert key in r
    assert r["runs"] == r["runs_by_stage"]["form"] + 16 and r["failed"] == 0
    assert r["beta"] > 3 and r["ci95"][0] <= r["p"] <= r["ci95"][1]
    params = uncertainty.resolve(paper)
    u = np.array([[r["design_point_u"][q.path] for q in params]])
    x = uncertainty.normal_to_physical(params, uncertainty.correlation_matrix(paper), u)[0]
    assert [r["design_point"][q.path] for q in params] == pytest.approx(x, rel=1e-12)
    assert sum(v**2 for v in r["alpha"].values()) == pytest.approx(1.0, abs=1e-12)


def test_reliability_command_bad_event_exit_2_no_output(tmp_path, capsys):
    out = tmp_path / "rel"
    assert main(["reliability", "--event", "d_rel@7<safe", "--out", str(out)]) == 2
    assert "not an analysis time" in capsys.readouterr().err
    assert not out.exists()
