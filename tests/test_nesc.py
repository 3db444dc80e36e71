"""NASA's NESC check cases through the vehicle engine on the WGS-84 Earth (issue #19).

* The compiled one-point kernels of `sepmj.physics.wgs84` equal the numpy functions.
* The engine's force pass (numba) equals its numpy reference (`forces.loads`) on
  the WGS-84 Earth and on the flat one.
* The flat Earth is untouched: a flat vehicle run is bit for bit the run of the
  code before the Earth switch (tests/data/nbody_flat_trace.npz).
* `environment.earth` and `[geodetic]`: bad input is a ScenarioError naming the key,
  and `sepmj simulate` exits 2 writing nothing.
* The start is the scenario's, trajectory.csv has the geodetic columns.
* The five packaged cases, flown over their full 30 s at their packaged step, meet
  issue #19's tolerances against the NASA median at every 0.1 s (`tools/nesc.py`).
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from sepmj.core import scenario
from sepmj.core.errors import ScenarioError
from sepmj.physics import wgs84
from sepmj.sim.nbody import forces, kernel, proximity
from sepmj.sim.nbody.engine import VehicleEngine
from sepmj.views import trajectory
from tests.conftest import load_tool

nesc = load_tool("nesc")
nd = nesc.nd
FLAT_FIXTURE = Path(__file__).parent / "data" / "nbody_flat_trace.npz"
needs_data = pytest.mark.skipif(not nd.DATA_DIR.is_dir(), reason="no ../shared/nesc data")

# Tolerances, each with its reason.
KERNEL_REL = 1e-14  # the same formula, term for term, in compiled and numpy code
ALT_M = 1e-8  # the height is a difference of 6.4e6 m terms: an ulp of them is 9.3e-10 m
FORCES_REL = 1e-12  # kernel against numpy reference: summation order only


def _points(n=400, seed=19):
    rng = np.random.default_rng(seed)
    lat = rng.uniform(-90, 90, n)
    lon = rng.uniform(-180, 180, n)
    alt = rng.uniform(-1000, 100000, n)
    lat[:3] = (90.0, -90.0, 0.0)
    return wgs84.geodetic_to_ecef(lat, lon, alt), alt


def test_compiled_gravity_is_the_numpy_one():
    r, _ = _points()
    g = np.array([wgs84.gravity_j2_at(*p) for p in r])
    assert np.abs(g - wgs84.gravity_j2(r)).max() <= KERNEL_REL * 9.9


def test_compiled_geodetic_height_is_the_numpy_one():
    r, alt = _points()
    h = np.array([wgs84.geodetic_alt_at(*p) for p in r])
    assert np.abs(h - wgs84.ecef_to_geodetic(r)[2]).max() < ALT_M
    assert np.abs(h - alt).max() < 1e-6  # and the round trip (tests/test_wgs84.py's bound)
    # an ECI position has the ECEF one's height (the ellipsoid turns about z)
    c = wgs84.r_eci_from_ecef(3600.0)
    h_eci = np.array([wgs84.geodetic_alt_at(*p) for p in r @ c.T])
    assert np.abs(h_eci - h).max() < ALT_M


def _kernel_and_reference(name: str, n: int = 3):
    """xfrc of the compiled force pass and of forces.loads at a perturbed start."""
    sc = scenario.load(name)
    e = VehicleEngine(sc, n)
    sim = e._sim()
    e.initial_state(sim.qpos, sim.qvel, e.compiled.model)
    sim.qvel[:] += np.random.default_rng(1).normal(0, 0.3, sim.qvel.shape)
    sim.forward()
    bodies, thr, hin = e._bodies(), e._thrusters(), e._hinges()
    env = e._env()
    pk = e._pack(bodies, thr, hin, env)
    on = np.ones((n, len(hin)), bool)
    x_ref, x_k = np.zeros_like(sim.xfrc_applied), np.zeros_like(sim.xfrc_applied)
    dt = sc.integration.timestep_s
    out = forces.loads(
        0.05, dt, sim.qvel, sim.xpos, sim.xipos, sim.xmat, sim.site_xpos, bodies, thr, hin, on,
        env, x_ref,
    )  # fmt: skip
    mach, qd = np.zeros((n, len(bodies))), np.zeros((n, len(bodies)))
    kernel.force_pass(
        0.05, dt, sim.qvel, sim.xpos, sim.xipos, sim.xmat, sim.site_xpos, *pk["bodies"],
        *pk["thrusters"], pk["h_int"], pk["h_axis"], pk["h_torque"], on, *pk["env"], x_k,
        mach, qd, np.zeros((n, len(bodies), 2)), proximity.none(n, len(bodies)),
    )  # fmt: skip
    return x_ref, x_k, out, mach, qd


@pytest.mark.parametrize("name", ["nesc-03", "nesc-09", "single", "staging"])
def test_force_pass_equals_its_numpy_reference(name):
    x_ref, x_k, out, mach, qd = _kernel_and_reference(name)
    scale = np.abs(x_ref).max()
    assert scale > 0
    assert np.abs(x_k - x_ref).max() <= FORCES_REL * scale
    assert mach == pytest.approx(out["mach"], rel=FORCES_REL)
    assert qd == pytest.approx(out["q_pa"], rel=FORCES_REL)


def test_wgs84_loads_are_j2_gravity_and_air_relative_drag():
    """nesc-09 at its start: gravity_j2 on the mass, drag against v - OMEGA x r."""
    sc = scenario.load("nesc-09")
    e = VehicleEngine(sc, 1)
    sim = e._sim()
    e.initial_state(sim.qpos, sim.qvel, e.compiled.model)
    sim.forward()
    bodies = e._bodies()
    xf = np.zeros_like(sim.xfrc_applied)
    forces.loads(
        0.0, sc.integration.timestep_s, sim.qvel, sim.xpos, sim.xipos, sim.xmat,
        sim.site_xpos, bodies, (), (),
        np.zeros((1, 0), bool), e._env(), xf,
    )  # fmt: skip
    b = bodies[0]
    rot = sim.xmat.reshape(1, -1, 3, 3)[:, b.id]
    r, v = sim.xipos[0, b.id], forces.com_velocity(b, sim.qvel, sim.xpos, sim.xipos, rot)[0][0]
    v_air = wgs84.air_velocity_eci(r, v)
    assert np.linalg.norm(v_air) == pytest.approx(304.8 * np.sqrt(2), rel=1e-12)
    rho = 1.225  # US76 at 0 m
    drag = -0.5 * rho * np.linalg.norm(v_air) * v_air * 0.1 * b.area_m2[0]
    want = b.mass_kg[0] * wgs84.gravity_j2(r) + drag
    assert xf[0, b.id, :3] == pytest.approx(want, rel=1e-4)  # US76's 1.2250 to 5 digits


def test_flat_vehicle_runs_are_unchanged():
    """The flat Earth's force pass is untouched by the WGS-84 switch: the traces of
    `single` (2 s) and `staging` (0.5 s), two worlds each, are those the code
    wrote before it, bit for bit (tests/data/nbody_flat_trace.npz, written at
    commit 6f58ae4; staging's traces rewritten when its thrusters' force became
    the law's mean over each step, issue 30: up to 1 mm and 3 mm/s at 0.5 s,
    with no other change to the flat force pass)."""
    want = np.load(FLAT_FIXTURE)
    runs = {
        "single": ["analysis.end_after_release_s=2.0", "analysis.times_after_release_s=[1.0, 2.0]"],
        "staging": [
            "analysis.end_after_release_s=0.5",
            "analysis.times_after_release_s=[0.25, 0.5]",
        ],
    }
    for name, ov in runs.items():
        tr = VehicleEngine(scenario.load(name, ov), 2).run().trace
        for key, v in tr.items():
            assert np.array_equal(v, want[f"{name}/{key}"]), (name, key)


# --- input --------------------------------------------------------------------------


def _load(name, *sets):
    return scenario.load(name, list(sets))


@pytest.mark.parametrize(
    ("sets", "key", "words"),
    [
        (['environment.earth="round"'], "environment.earth", "unknown Earth model"),
        (["geodetic.lat_deg=90.5"], "geodetic.lat_deg", "[-90.0, 90.0]"),
        (["geodetic.lat_deg=-91"], "geodetic.lat_deg", "[-90.0, 90.0]"),
        (["geodetic.alt_m=-1000.5"], "geodetic.alt_m", "below -1000 m"),
        (["geodetic.alt_m=86000.5"], "geodetic.alt_m", "atmosphere table's top"),
        (['geodetic.rates_wrt="body"'], "geodetic.rates_wrt", "must be one of"),
        (["geodetic.v_ned_m_s=[1.0, 2.0]"], "geodetic.v_ned_m_s", "three numbers"),
        (["environment.wind=true"], "environment.wind", "still air"),
        (["environment.earth_rotation=false"], "environment.earth_rotation", "always turns"),
        (['environment.earth="flat"'], "separation", "required key is missing"),
    ],
)
def test_bad_wgs84_input_names_the_key(sets, key, words):
    with pytest.raises(ScenarioError) as e:
        _load("nesc-06", *sets)
    assert e.value.key == key
    assert words in str(e.value)
    assert "nesc-06" in str(e.value)


def test_heights_above_the_table_need_no_air():
    sc = _load("nesc-01", "geodetic.alt_m=100000", "environment.atmosphere=false")
    assert sc.geodetic.alt_m == 100000.0


def test_missing_geodetic_and_flat_geodetic_are_errors(tmp_path):
    text = Path(scenario.resolve("nesc-01")).read_text()
    no_geo = text[: text.index("[geodetic]")] + text[text.index("[environment]") :]
    p = tmp_path / "no_geo.toml"
    p.write_text(no_geo)
    with pytest.raises(ScenarioError, match="required key is missing") as e:
        scenario.load(p)
    assert e.value.key == "geodetic"
    with pytest.raises(ScenarioError) as e:  # [geodetic] on the flat Earth
        scenario.load("single", ["geodetic.alt_m=100.0", "geodetic.lat_deg=0.0"])
    assert e.value.key == "geodetic"


def test_the_paper_format_flies_the_flat_earth_only():
    assert scenario.load("paper").environment.earth == "flat"
    with pytest.raises(ScenarioError) as e:
        scenario.load("paper", ['environment.earth="wgs84"'])
    assert e.value.key == "environment.earth" and "needs the vehicle format" in str(e.value)
    with pytest.raises(ScenarioError, match="unknown Earth model"):
        scenario.load("paper", ['environment.earth="globe"'])


@pytest.mark.parametrize(
    "sets",
    [
        ['environment.earth="round"'],
        ["geodetic.lat_deg=95"],
        ["geodetic.alt_m=-2000"],
        ["geodetic.alt_m=90000"],
    ],
)
def test_simulate_exits_2_and_writes_nothing(tmp_path, sets, capsys):
    """`sepmj simulate` (its `main`, in this process: the exit status of the
    program, whose process-level exit without a traceback tests/test_cli.py checks)."""
    from sepmj.cli.main import main

    out = tmp_path / "out"
    args = ["simulate", "nesc-06", "--out", str(out)]
    for s in sets:
        args += ["--set", s]
    rc = main(args)
    err = capsys.readouterr().err
    assert rc == 2, err
    assert sets[0].split("=")[0] in err and "Traceback" not in err
    assert err.strip().count("\n\n") == 0  # one paragraph
    assert not out.exists()


# --- the start and the outputs ------------------------------------------------------


def test_the_start_is_the_scenarios():
    """t = 0 of the trace, through nesc_outputs, gives [geodetic] back (case 9: yaw
    90, 1,000 ft/s east and up, at rest relative to the Earth)."""
    sc = _load(
        "nesc-09", "analysis.end_after_release_s=0.1", "analysis.times_after_release_s=[0.1]"
    )
    t, out = nesc.fly(
        9, ("analysis.end_after_release_s=0.1", "analysis.times_after_release_s=[0.1]")
    )
    g = sc.geodetic
    assert out["lat_deg"][0] == pytest.approx(g.lat_deg, abs=1e-12)
    assert out["lon_deg"][0] == pytest.approx(g.lon_deg, abs=1e-12)
    assert out["alt_m"][0] == pytest.approx(g.alt_m, abs=1e-8)
    v = [out[k][0] for k in ("v_north_m_s", "v_east_m_s", "v_down_m_s")]
    assert v == pytest.approx(list(g.v_ned_m_s), abs=1e-9)
    e = [out[k][0] for k in ("yaw_deg", "pitch_deg", "roll_deg")]
    assert e == pytest.approx(list(g.euler_deg), abs=1e-9)
    w = [out[k][0] for k in ("p_deg_s", "q_deg_s", "r_deg_s")]
    assert w == pytest.approx([0.0, -np.degrees(wgs84.OMEGA_RAD_S), 0.0], abs=1e-15)


def test_trajectory_csv_has_the_geodetic_columns(tmp_path):
    ov = ["analysis.end_after_release_s=0.5", "analysis.times_after_release_s=[0.5]"]
    res = VehicleEngine(scenario.load("nesc-03", ov), 1).run()
    path = trajectory.write_csv(res, tmp_path / "trajectory.csv")
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    head = rows[0]
    data = np.array(rows[1:], dtype=float)
    col = {c: data[:, head.index(c)] for c in head}
    tr = res.trace
    want = wgs84.nesc_outputs(
        tr["t_s"][:, 0], tr["pos_m"][:, 0, 0], tr["vel_m_s"][:, 0, 0], tr["quat_wxyz"][:, 0, 0],
        tr["rates_rad_s"][:, 0, 0],
    )  # fmt: skip
    for key in (*trajectory.GEODETIC_COLUMNS, "yaw_deg", "pitch_deg", "roll_deg", "p_deg_s",
                "q_deg_s", "r_deg_s"):  # fmt: skip
        assert np.array_equal(col[f"brick.{key}"], want[key]), key
    assert col["brick.alt_m"][0] == pytest.approx(9144.0, abs=1e-8)
    # the flat Earth's csv has none of them
    flat = trajectory.columns(
        VehicleEngine(
            scenario.load(
                "single",
                ["analysis.end_after_release_s=0.1", "analysis.times_after_release_s=[0.1]"],
            )
        ).run()
    )
    assert "sphere.lat_deg" not in flat and "sphere.yaw_deg" in flat


# --- the check cases ----------------------------------------------------------------


@pytest.fixture(scope="module")
def refs():
    return {case: nd.reference(case) for case in nd.CASES}


@needs_data
@pytest.mark.parametrize("case", sorted(nd.CASES))
def test_case_meets_issue_19s_tolerances(case, refs):
    """The packaged scenario over its 30 s, every variable within issue #19's
    tolerance of the NASA median at every 0.1 s (nd.CASES[case].tolerance)."""
    t, out = nesc.fly(case)
    assert t[-1] == pytest.approx(30.0)
    rows = nd.compare(case, out, t, ref=refs[case])
    assert len(rows) == 13
    failed = [r for r in rows if not r.passed]
    assert not failed, failed


TWO_BODIES = """
name = "two"
description = "two free bodies, one behind the other, on the WGS-84 Earth"
[[bodies]]
name = "front"
mass_kg = 3.0
x_cg_m = 0.5
ixx_kg_m2 = 1.0
iyy_kg_m2 = 2.0
izz_kg_m2 = 2.0
[bodies.geometry]
length_m = 1.0
diameter_m = 0.3
[[bodies]]
name = "back"
mass_kg = 1.0
x_cg_m = 0.5
ixx_kg_m2 = 1.0
iyy_kg_m2 = 2.0
izz_kg_m2 = 2.0
[bodies.geometry]
length_m = 1.0
diameter_m = 0.3
[bodies.placement]
x_m = -1.5
[geodetic]
lat_deg = 40.0
lon_deg = -105.0
alt_m = 1500.0
v_ned_m_s = [10.0, -20.0, 5.0]
euler_deg = [30.0, 10.0, -20.0]
rates_deg_s = [5.0, -10.0, 15.0]
[environment]
earth = "wgs84"
wind = false
[integration]
timestep_s = 0.001
integrator = "rk4"
[analysis]
times_after_release_s = [0.1]
end_after_release_s = 0.1
trace_interval_s = 0.1
"""


def test_a_stack_is_placed_rigidly_about_its_cg(tmp_path):
    """Two bodies 1.5 m apart: the stack's CG is at [geodetic], each body moves with
    it as one rigid body (v = v_cg + w x r), and each has the stack's attitude and
    rates; the summary reports the geodetic state."""
    p = tmp_path / "two.toml"
    p.write_text(TWO_BODIES)
    sc = scenario.load(p)
    res = VehicleEngine(sc, 1).run()
    tr = res.trace
    pos, vel = tr["pos_m"][0, 0], tr["vel_m_s"][0, 0]  # (2, 3) at t = 0
    g = sc.geodetic
    st = wgs84.initial_state(
        g.lat_deg, g.lon_deg, g.alt_m, np.array(g.v_ned_m_s), np.array(g.euler_deg),
        np.radians(g.rates_deg_s),
    )  # fmt: skip
    cg = (3.0 * pos[0] + pos[1]) / 4.0
    assert cg == pytest.approx(st["r_eci_m"], abs=1e-8)
    assert np.linalg.norm(pos[0] - pos[1]) == pytest.approx(1.5, abs=1e-9)
    c = wgs84.dcm_from_quat(st["quat_eci_body_wxyz"])
    w = c @ st["omega_body_inertial_rad_s"]
    for k in range(2):
        assert vel[k] == pytest.approx(st["v_eci_m_s"] + np.cross(w, pos[k] - cg), abs=1e-9)
        assert wgs84.dcm_from_quat(tr["quat_wxyz"][0, 0, k]) == pytest.approx(c, abs=1e-12)
        assert tr["rates_rad_s"][0, 0, k] == pytest.approx(st["omega_body_inertial_rad_s"])
    from sepmj.views import vsummary

    s = vsummary.summarize(res)
    assert s["earth"] == "wgs84"
    assert s["bodies"][0]["final"]["geodetic"]["alt_m"] == pytest.approx(1500.0, abs=20.0)
    assert "(geodetic)" in vsummary.format_text(s)


@needs_data
def test_the_tool_writes_the_table_and_the_figure(tmp_path, capsys):
    short = [
        "--set",
        "analysis.end_after_release_s=2.0",
        "--set",
        "analysis.times_after_release_s=[2.0]",
    ]
    js = tmp_path / "t.json"
    code = nesc.main(["--cases", "2", "--json", str(js), "--figures", str(tmp_path), *short])
    assert code == 0
    rows = json.loads(js.read_text())
    assert len(rows) == 13 and all(r["passed"] and r["case"] == 2 for r in rows)
    assert (tmp_path / "nesc_case_02.png").stat().st_size > 0
    assert "13 of 13 pass" in capsys.readouterr().out
    assert (
        nesc.main(["--cases", "1", "--data", str(tmp_path / "none"), "--no-figures", *short]) == 2
    )
    with pytest.raises(SystemExit):
        nesc.main(["--cases", "4"])


@needs_data
def test_the_step_study_reports_fractions_of_the_tolerances():
    entries = nesc.study([2], integrators=("rk4", "euler"), steps_s=(0.01,))
    assert [(e["integrator"], e["passed"]) for e in entries] == [("rk4", True), ("euler", False)]
    rk4, euler = entries
    assert max(rk4[g] for g in nesc.STUDY_GROUPS) < 0.01  # RK4 tumbles the brick right
    assert euler["rates"] > 10.0  # semi-implicit Euler at 10 ms: 44 times the rate tolerance
    text = nesc.format_study(entries)
    assert text.splitlines()[0].startswith("case") and "NO" in text.splitlines()[2]


def test_each_world_starts_at_its_own_geodetic_values():
    """[geodetic]'s numbers are per-world parameters (dispersions, sweeps)."""
    sc = _load(
        "nesc-06", "analysis.end_after_release_s=0.1", "analysis.times_after_release_s=[0.1]"
    )
    ov = {"geodetic.lat_deg": np.array([0.0, 45.0]), "geodetic.alt_m": np.array([9144.0, 100.0])}
    tr = VehicleEngine(sc, 2, ov).run().trace
    lat, _, alt = wgs84.ecef_to_geodetic(tr["pos_m"][0, :, 0])
    assert lat == pytest.approx([0.0, 45.0], abs=1e-12)
    assert alt == pytest.approx([9144.0, 100.0], abs=1e-8)


@pytest.mark.skipif(not nd.SHARED_DIR.is_dir(), reason="no ../shared/nesc to compare the copy with")
@pytest.mark.parametrize("case", [1, 2, 3, 6, 9])
def test_the_vendored_data_is_the_shared_data(case):
    """tests/data/nesc (the grid rows, gzipped) gives the same median and spread."""
    a = nd.reference(case, data_dir=nd.SHARED_DIR)
    b = nd.reference(case, data_dir=nd.VENDORED_DIR)
    assert sorted(a.median) == sorted(b.median)
    for k in a.median:
        assert np.array_equal(a.median[k], b.median[k], equal_nan=True), k
        assert np.array_equal(a.spread[k], b.spread[k], equal_nan=True), k
