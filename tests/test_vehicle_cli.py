"""The vehicle format from the command line: packaged vehicles run by name,
trajectory.csv is what its docstring says, bad input exits 2 with one paragraph
that names the file, the key and the reason, and writes nothing."""

from __future__ import annotations

import csv
import json
import re

import pytest

from sepmj.cli.main import main
from sepmj.core import scenario
from sepmj.views import trajectory

VEHICLES = ("single", "staging", "fairing", "strapon")


def test_packaged_vehicles_are_listed():
    assert set(VEHICLES) <= set(scenario.packaged_names())


@pytest.mark.slow
@pytest.mark.parametrize("name", VEHICLES)
def test_simulate_a_packaged_vehicle(name, tmp_path, capsys):
    short = [
        "--set",
        "analysis.end_after_release_s=1.0",
        "--set",
        "analysis.times_after_release_s=[1.0]",
    ]
    assert main(["simulate", name, "--out", str(tmp_path), *short]) == 0
    written = {p.name for p in tmp_path.iterdir()}
    assert {"summary.json", "trajectory.csv", "vehicle.xml", "separation.rrd"} <= written
    s = json.loads((tmp_path / "summary.json").read_text())
    sc = scenario.load(name)
    assert [b["name"] for b in s["bodies"]] == list(sc.body_names)
    assert [p["name"] for p in s["pairs"]] == [p.name for p in sc.pairs]
    for p in s["pairs"]:
        assert p["min_clearance_m"] is not None and p["recontact"] in (True, False)
    out = capsys.readouterr().out
    for p in sc.pairs:
        assert p.name in out


def test_trajectory_columns_are_documented(tmp_path):
    sc = scenario.load("fairing", ["analysis.end_after_release_s=0.05",
                                   "analysis.times_after_release_s=[0.05]"])  # fmt: skip
    from sepmj.sim.nbody.engine import VehicleEngine

    res = VehicleEngine(sc, 1).run()
    path = trajectory.write_csv(res, tmp_path / "trajectory.csv")
    with open(path) as f:
        rows = list(csv.reader(f))
    header = rows[0]
    assert header[0] == "t_s" and len(rows) == len(res.trace["t_s"]) + 1
    doc = trajectory.__doc__
    for col in header[1:]:
        owner, _, field = col.partition(".")
        assert owner in sc.body_names or owner in [p.name for p in sc.pairs], col
        assert f"`BODY.{field}`" in doc or f"`PAIR.{field}`" in doc, f"{col} is not documented"
    assert all(len(r) == len(header) for r in rows)


# The paper case's trajectory.csv against its own trace and summary. Velocities
# are the leapfrog's v(t); a central difference of the positions over +-1 step
# (4 ms) differs from it by dt^2 / 6 of the jerk, under 1 mm/s in coast and up
# to ~0.1 m/s in the steps around the spring stroke and bag ejection, which the
# check leaves out. Body rates against the attitude's central difference: both
# are O(dt^2) estimates of the rate, and the booster's pitch rate oscillates
# fast after release (its short period), where they differ by up to 1.2% of the
# largest rate; the check allows 5% of it. Rates in world axes instead of body
# axes would put ~9.5% of the pitch rate into p (the 5.5 deg heading and 36 deg
# climb turn the body y axis in the world), and deg/s against rad/s is 57x.
CSV_VEL_ABS_M_S = 0.005
CSV_RATE_REL = 0.05


def test_the_paper_case_writes_its_trajectory(tmp_path):
    import numpy as np
    from scipy.spatial.transform import Rotation

    assert main(["simulate", "--out", str(tmp_path), "--quiet"]) == 0
    with open(tmp_path / "trajectory.csv") as f:
        rows = list(csv.reader(f))
    header, data = rows[0], np.array(rows[1:], float)
    col = {c: data[:, i] for i, c in enumerate(header)}
    doc = trajectory.__doc__
    for c in header[1:]:
        owner, _, field = c.partition(".")
        assert owner in ("booster", "payload", "chute", "booster-payload"), c
        assert f"`BODY.{field}`" in doc or f"`PAIR.{field}`" in doc, f"{c} is not documented"
    s = json.loads((tmp_path / "summary.json").read_text())
    t = col["t_s"]
    for row in s["analysis_times"]:
        k = int(np.argmin(np.abs(t - row["t_after_release_s"])))
        assert col["booster-payload.d_rel_m"][k] == row["d_rel_m"]
    # summary.json's bodies and pairs, by name, as a vehicle's
    assert [b["name"] for b in s["bodies"]] == ["booster", "payload", "chute"]
    (pair,) = s["pairs"]
    assert pair["name"] == "booster-payload"
    assert pair["d_rel_m"] == [r["d_rel_m"] for r in s["analysis_times"]]
    assert pair["min_clearance_m"] == s["min_clearance_m"]
    assert pair["t_reach_safe_s"] == s["t_reach"]["safe"]["t_s"]
    assert s["bodies"][1]["final"]["pos_m"] == [col[f"payload.{a}_m"][-1] for a in "xyz"]
    dt = t[1] - t[0]
    coast = (t > 0.1) & (t < 0.55)  # after the stroke, before the bag ejection
    idx = np.nonzero(coast)[0]
    for b in ("booster", "payload"):
        for ax in "xyz":
            fd = (col[f"{b}.{ax}_m"][idx + 1] - col[f"{b}.{ax}_m"][idx - 1]) / (2 * dt)
            v = col[f"{b}.v{ax}_m_s"][idx]
            assert np.max(np.abs(fd - v)) <= CSV_VEL_ABS_M_S, (b, ax)
        q = np.stack([col[f"{b}.q{c}"] for c in "wxyz"], 1)
        r = Rotation.from_quat(q, scalar_first=True)
        # body rates: R(t)^-1 R(t + dt) is a turn of omega dt about body axes
        w_fd = (r[idx - 1].inv() * r[idx + 1]).as_rotvec() / (2 * dt)
        rates = np.radians(np.stack([col[f"{b}.{c}_deg_s"] for c in "pqr"], 1))[idx]
        scale = np.max(np.linalg.norm(rates, axis=1))
        assert scale > 1e-3  # they do pitch: the check can fail
        assert np.max(np.abs(w_fd - rates)) <= CSV_RATE_REL * scale, b
    # Mach and q of each body: about the separation's Mach 1.5 at the start
    assert col["booster.mach"][0] == pytest.approx(1.5, abs=1e-6)
    assert col["chute.mach"][0] == pytest.approx(1.5, abs=1e-3)
    assert col["chute.q_pa"][0] == pytest.approx(col["payload.q_pa"][0], rel=1e-3)


BASE = """
name = "bad"
description = "bad input"
[[bodies]]
name = "a"
mass_kg = 10.0
x_cg_m = 0.5
ixx_kg_m2 = 1.0
iyy_kg_m2 = 2.0
izz_kg_m2 = 2.0
[bodies.geometry]
length_m = 1.0
diameter_m = 0.3
[[bodies]]
name = "b"
mass_kg = 10.0
x_cg_m = 0.5
ixx_kg_m2 = 1.0
iyy_kg_m2 = 2.0
izz_kg_m2 = 2.0
[bodies.geometry]
length_m = 1.0
diameter_m = 0.3
[bodies.placement]
x_m = -1.01
[[sites]]
name = "pin"
body = "a"
x_m = 1.0
[[pairs]]
a = "a"
b = "b"
[separation]
mach = 0.5
altitude_m = 1000.0
flight_path_angle_deg = 0.0
heading_deg = 0.0
"""

THRUSTER = """
[[thrusters]]
name = "t"
body = "a"
site = "pin"
time_s = TIMES
thrust_n = [0.0, 10.0, 0.0]
"""

CASES = {
    "mechanism names an unknown body": (
        BASE + '[[welds]]\nname = "w"\nbody_a = "a"\nbody_b = "c"\n',
        "welds.w.body_b", "unknown body 'c'",
    ),
    "mechanism names a site the MJCF lacks": (
        BASE + '[[springs]]\nname = "s"\nsite_a = "pin"\nsite_b = "nowhere"\n'
        "stiffness_n_m = 1000.0\ncompression_m = 0.01\n",
        "springs.s.site_b", "unknown site 'nowhere'",
    ),
    "pair names one body twice": (
        BASE + '[[pairs]]\na = "b"\nb = "b"\n', "pairs.b-b.b", "'b' is named twice",
    ),
    "two bodies with the same name": (
        BASE.replace('name = "b"', 'name = "a"', 1).replace('[[pairs]]\na = "a"\nb = "b"\n', ""),
        "bodies.a.name", "two bodies are named 'a'",
    ),
    "a body without mass": (
        BASE.replace("mass_kg = 10.0\n", "", 1), "bodies.a.mass_kg", "required key is missing",
    ),
    "a thrust table whose times do not increase": (
        BASE + THRUSTER.replace("TIMES", "[0.0, 0.5, 0.5]"), "thrusters.t.time_s",
        "strictly increasing",
    ),
    "a hinge without an axis": (
        BASE + '[[joints]]\nname = "h"\nbody = "a"\nparent = "b"\nsite = "pin"\n',
        "joints.h.axis", "a hinge needs an axis",
    ),
    "a pair whose bodies have no collision geometry": (
        BASE.replace("[bodies.geometry]\nlength_m = 1.0\ndiameter_m = 0.3\n[bodies.placement]",
                     "[bodies.placement]"),  # fmt: skip
        "pairs.a-b.b", "no collision geometry",
    ),
    "a CG off its body": (
        BASE.replace("x_cg_m = 0.5", "x_cg_m = 3.0", 1), "bodies.a.x_cg_m", "outside",
    ),
    "a site off its body": (
        BASE.replace('body = "a"\nx_m = 1.0', 'body = "a"\nx_m = 1.0\ny_m = 2.0'),
        "sites.pin.x_m", "is off body 'a'",
    ),
    "a negative mass": (
        BASE.replace("mass_kg = 10.0", "mass_kg = -1.0", 1), "bodies.a.mass_kg", "must be > 0",
    ),
}  # fmt: skip


@pytest.mark.parametrize("case", list(CASES))
def test_bad_vehicle_exits_2_with_one_paragraph_and_writes_nothing(case, tmp_path, capsys):
    text, key, reason = CASES[case]
    f = tmp_path / "bad.toml"
    f.write_text(text)
    out = tmp_path / "out"
    assert main(["simulate", str(f), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert "Traceback" not in err and "\n\n" not in err
    assert str(f) in err and f"'{key}'" in err and reason in err, err
    assert not out.exists()


def test_the_bad_base_is_good(tmp_path):
    f = tmp_path / "good.toml"
    f.write_text(BASE + THRUSTER.replace("TIMES", "[0.0, 0.5, 1.0]"))
    sc = scenario.load(f)
    assert sc.body_names == ("a", "b")


def test_set_addresses_a_body_by_name():
    sc = scenario.load(
        "fairing",
        ["bodies.fairing_left.mass_kg=130", "pairs.payload-fairing_left.safe_distance_m=4"],
    )
    assert sc.body("fairing_left").mass_kg == 130.0
    assert sc.pairs[0].safe_distance_m == 4.0
    with pytest.raises(scenario.ScenarioError, match=re.escape("bodies.fairing_left.mass_kg")):
        scenario.load("fairing", ["bodies.fairing_left.mass_kg=0"])
