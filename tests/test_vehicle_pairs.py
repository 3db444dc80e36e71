"""A vehicle's pairs (issue 30, points 3 and 4): bodies that overlap at the start
are refused; a pair opens only once no mechanism joins its bodies, its minimum
and recontact are judged after that, and its analysis times and clearance
windows can count from its own opening."""

from __future__ import annotations

import json

import numpy as np
import pytest

from sepmj.cli.main import main
from sepmj.core import scenario
from sepmj.core.errors import ScenarioError
from sepmj.sim.nbody.engine import VehicleEngine
from sepmj.sim.nbody.overlap import START_OVERLAP_TOL_M

STAGE = """
[[bodies]]
name = "{name}"
mass_kg = {mass}
x_cg_m = 1.0
ixx_kg_m2 = 3.0
iyy_kg_m2 = 35.0
izz_kg_m2 = 35.0
[bodies.geometry]
length_m = 2.0
diameter_m = 0.5
[bodies.placement]
x_m = {x}
"""

# Three stages, 2 mm apart: s1 (aft), s2, s3 (forward). The first weld lets s1
# go at +0.05 s; the second holds s2 and s3 until +1.05 s. A spring between
# each two stages, compressed 5 cm, pushes them apart once free.
TAIL = """
[[sites]]
name = "s1_top"
body = "s1"
x_m = 0.0
[[sites]]
name = "s2_bottom"
body = "s2"
x_m = 2.0
[[sites]]
name = "s2_top"
body = "s2"
x_m = 0.0
[[sites]]
name = "s3_bottom"
body = "s3"
x_m = 2.0
[[welds]]
name = "w12"
body_a = "s1"
body_b = "s2"
release_time_s = 0.05
[[welds]]
name = "w23"
body_a = "s2"
body_b = "s3"
release_time_s = 1.05
[[springs]]
name = "k12"
site_a = "s1_top"
site_b = "s2_bottom"
stiffness_n_m = 20000.0
compression_m = 0.05
[[springs]]
name = "k23"
site_a = "s2_top"
site_b = "s3_bottom"
stiffness_n_m = 20000.0
compression_m = 0.05
[[pairs]]
a = "s1"
b = "s2"
[[pairs]]
a = "s2"
b = "s3"
[[pairs]]
a = "s1"
b = "s3"
[separation]
mach = 0.0
altitude_m = 1000.0
flight_path_angle_deg = 0.0
heading_deg = 0.0
[environment]
atmosphere = false
gravity = false
earth_rotation = false
wind = false
[integration]
timestep_s = 0.001
[analysis]
times_after_release_s = [0.5, 1.2]
end_after_release_s = 1.5
trace_interval_s = 0.001
"""
RELEASE_2_S = 1.05
DT_S = 0.001


def three_stage(tmp_path, x3: float = 0.0, x2: float = -2.002, x1: float = -4.004):
    """The three-stage stack's file; x1, x2, x3: the stages' forward ends, m."""
    text = "".join(
        STAGE.format(name=n, mass=m, x=x)
        for n, m, x in (("s1", 100.0, x1), ("s2", 80.0, x2), ("s3", 50.0, x3))
    )
    p = tmp_path / "three.toml"
    p.write_text('name = "three"\ndescription = "a three-stage stack"\n' + text + TAIL)
    return p


# ------------------------------------------------------------ point 3: overlap


def test_bodies_overlapping_at_the_start_are_refused(tmp_path, capsys):
    path = three_stage(tmp_path, x2=-1.5)  # s2's forward 0.5 m inside s3
    assert main(["simulate", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "'s2'" in err and "'s3'" in err and "overlap" in err
    assert "by 0.5 m" in err, err
    assert "Traceback" not in err
    assert not (tmp_path / "out").exists()  # nothing written


def test_overlap_names_the_set_that_placed_the_body(tmp_path):
    path = three_stage(tmp_path)
    sc = scenario.load(path, ["bodies.s2.placement.x_m=-1.99"])  # 10 mm into s3
    with pytest.raises(ScenarioError) as e:
        VehicleEngine(sc, 1)
    assert e.value.file.startswith("--set bodies.s2.placement.x_m")
    assert "by 0.01 m" in e.value.reason


@pytest.mark.parametrize(
    "x2",
    [-2.0, -2.002, -2.0 + 0.5 * START_OVERLAP_TOL_M],  # touching, a gap, within the tolerance
)
def test_touching_or_a_stated_gap_stays_allowed(tmp_path, x2):
    sc = scenario.load(three_stage(tmp_path, x2=x2), ["analysis.end_after_release_s=1.2"])
    VehicleEngine(sc, 1)  # builds: no error


def test_bodies_that_do_not_collide_are_not_checked(tmp_path):
    """A body without collision (a canopy, collision = false) may sit inside another."""
    path = three_stage(tmp_path, x2=-1.5)
    sc = scenario.load(
        path,
        ["bodies.s2.geometry.collision=false", "pairs=[]", "analysis.end_after_release_s=1.2"],
    )
    VehicleEngine(sc, 1)


@pytest.mark.parametrize("name", ["staging", "fairing", "strapon", "single", "paper-vehicle"])
def test_packaged_vehicles_pass_the_overlap_check(name):
    from sepmj.sim.nbody.build import build
    from sepmj.sim.nbody.overlap import start_overlaps

    sc = scenario.vehicle_form(scenario.load(name, ["integration.engine=general"]))
    assert start_overlaps(sc, build(sc)) == []


# ------------------------------------------------------------ point 4: opening


@pytest.fixture(scope="module")
def stack(tmp_path_factory):
    sc = scenario.load(three_stage(tmp_path_factory.mktemp("three")))
    return sc, VehicleEngine(sc, 1).run()


def test_a_welded_pair_opens_when_its_weld_releases(stack):
    _, res = stack
    p = res.pair("s2-s3")
    assert p.opened_time_s[0] == pytest.approx(RELEASE_2_S, abs=DT_S * 1.01)
    # the minimum is the smallest clearance after the release, not the welded gap
    assert p.min_clearance_time_s[0] >= p.opened_time_s[0]
    tr = res.trace
    after = tr["t_s"][:, 0] >= p.opened_time_s[0]
    c = tr["clearance_m"][after, 0, 1]
    assert p.min_clearance_m[0] <= c.min() + 1e-12
    assert not p.recontact[0]


def test_a_pair_joined_through_a_chain_opens_when_the_chain_breaks(stack):
    _, res = stack
    # s1-s3: no weld of its own, joined through s2 until w12 releases
    assert res.pair("s1-s3").opened_time_s[0] == pytest.approx(0.05, abs=DT_S * 1.01)
    assert res.pair("s1-s2").opened_time_s[0] == pytest.approx(0.05, abs=DT_S * 1.01)


def test_joined_pairs_is_the_connected_component():
    from sepmj.sim.nbody.watch import joined_pairs

    links = np.array([[0, 1], [1, 2], [3, 4]])
    pairs = np.array([[0, 2], [0, 3], [3, 4], [2, 0]])
    on = np.array([[True, True, True], [False, True, True], [True, True, False]])
    got = joined_pairs(on, links, pairs, 5)
    want = [[True, False, True, True], [False, False, True, False], [True, False, False, True]]
    assert got.tolist() == want


def test_times_relative_to_open(tmp_path, stack):
    """Analysis times and a window stated after each pair's opening are read there."""
    _, run = stack
    sc = scenario.load(
        three_stage(tmp_path),
        ["analysis.times_relative_to=\"open\"", "analysis.times_after_release_s=[0.1, 0.4]",
         "analysis.clearance_windows_s=[[0.0, 0.2]]"],
    )  # fmt: skip
    res = VehicleEngine(sc, 1).run()
    p = res.pair("s2-s3")
    assert p.times_relative_to == "open"
    t_open = p.opened_time_s[0]
    tr = run.trace
    t = tr["t_s"][:, 0]
    c = tr["clearance_m"][:, 0, 1]
    d = tr["d_rel_m"][:, 0, 1]
    for j, ta in enumerate((0.1, 0.4)):
        k = int(np.argmin(np.abs(t - (t_open + ta))))  # a step: the value is the sample
        assert p.clearance_at_m[0, j] == pytest.approx(c[k], abs=1e-9)
        assert p.d_rel_m[0, j] == pytest.approx(d[k], abs=1e-9)
    # the window [0, 0.2] s after the opening: its minimum over exactly that span
    span = (t >= t_open - 1e-9) & (t <= t_open + 0.2 + 1e-9)
    assert p.min_clearance_window_m[0, 0] == pytest.approx(c[span].min(), abs=1e-12)
    assert t_open <= p.min_clearance_window_time_s[0, 0] <= t_open + 0.2 + 1e-9
    # s1-s3 opened at +0.05 s: its own clock
    q = res.pair("s1-s3")
    k = int(np.argmin(np.abs(t - (q.opened_time_s[0] + 0.1))))
    assert q.d_rel_m[0, 0] == pytest.approx(tr["d_rel_m"][k, 0, 2], abs=1e-9)


def test_a_window_on_the_run_clock(tmp_path, stack):
    _, run = stack
    sc = scenario.load(three_stage(tmp_path), ["analysis.clearance_windows_s=[[1.1, 1.3]]"])
    p = VehicleEngine(sc, 1).run().pair("s2-s3")
    t, c = run.trace["t_s"][:, 0], run.trace["clearance_m"][:, 0, 1]
    span = (t >= 1.1 - 1e-9) & (t <= 1.3 + 1e-9)
    assert p.min_clearance_window_m[0, 0] == pytest.approx(c[span].min(), abs=1e-12)


def test_summary_states_the_clock_and_windows(tmp_path, capsys):
    out = tmp_path / "out"
    args = ["simulate", str(three_stage(tmp_path)), "--out", str(out),
            "--set", 'analysis.times_relative_to="open"',
            "--set", "analysis.times_after_release_s=[0.1]",
            "--set", "analysis.clearance_windows_s=[[0.0, 0.2]]"]  # fmt: skip
    assert main(args) == 0, capsys.readouterr().err
    s = json.loads((out / "summary.json").read_text())
    p = next(x for x in s["pairs"] if x["name"] == "s2-s3")
    assert p["times_relative_to"] == "open"
    assert p["opened_time_s"] == pytest.approx(RELEASE_2_S, abs=DT_S * 1.01)
    assert p["clearance_windows"][0]["t0_s"] == 0.0
    assert p["clearance_windows"][0]["min_clearance_m"] is not None
    text = capsys.readouterr().out
    assert "after its opening" in text
    assert _undocumented(out / "summary.json", s) == []


def _undocumented(path, data) -> list[str]:
    """The keys of a JSON output that `sepmj.core.outputdoc` does not document."""
    from sepmj.core import outputdoc

    def keys(v, prefix=""):
        if isinstance(v, dict):
            return set().union(*(keys(x, f"{prefix}.{k}" if prefix else k) for k, x in v.items()))
        if isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            return set().union(*(keys(x, prefix + "[]") for x in v))
        return {prefix} if prefix else set()

    return sorted(k for k in keys(data) if not outputdoc.documented(path, k))


@pytest.mark.parametrize(
    "sets, key",
    [
        (['analysis.times_relative_to="release"'], "analysis.times_relative_to"),
        (["analysis.clearance_windows_s=[[0.5, 0.2]]"], "analysis.clearance_windows_s"),
        (["analysis.clearance_windows_s=[[0.5, 9.0]]"], "analysis.clearance_windows_s"),
    ],
)
def test_bad_clock_or_window_is_refused(tmp_path, sets, key):
    with pytest.raises(ScenarioError) as e:
        scenario.load(three_stage(tmp_path), sets)
    assert e.value.key == key


def test_the_paper_format_takes_the_run_clock_only():
    with pytest.raises(ScenarioError) as e:
        scenario.load("paper", ['analysis.times_relative_to="open"'])
    assert e.value.key == "analysis.times_relative_to"


def test_a_window_is_a_campaign_quantity(tmp_path):
    """PAIR:min_clearance@T0..T1 reads the window's column of the samples."""
    from sepmj.core.errors import SepmjError
    from sepmj.uq import pairquantities, vehicle

    sc = scenario.load(three_stage(tmp_path), ["analysis.clearance_windows_s=[[1.1, 1.3]]"])
    res = VehicleEngine(sc, 2).run(trace=False)
    cols = vehicle.columns(res)
    q = pairquantities.parse_pair_quantity("s3-s2:min_clearance@1.1..1.3", sc)
    assert q.text == "s2-s3:min_clearance@1.1..1.3"
    np.testing.assert_array_equal(q.values(cols), res.pair("s2-s3").min_clearance_window_m[:, 0])
    assert q.text in [x.text for x in pairquantities.pair_quantities(sc)]
    with pytest.raises(SepmjError, match="not a declared window"):
        pairquantities.parse_pair_quantity("s2-s3:min_clearance@0..1", sc)


def test_a_time_after_opening_past_the_run_is_refused(tmp_path, capsys):
    # s2-s3 opens at +1.05 s: 0.6 s after it is +1.65 s, past the run's 1.5 s
    args = ["simulate", str(three_stage(tmp_path)), "--out", str(tmp_path / "out"),
            "--set", 'analysis.times_relative_to="open"',
            "--set", "analysis.times_after_release_s=[0.6]"]  # fmt: skip
    assert main(args) == 2
    err = capsys.readouterr().err
    assert "s2-s3 opened at +1.050 s" in err and "end_after_release_s" in err, err
    assert "Traceback" not in err
