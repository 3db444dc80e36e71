"""A vehicle's per-pair events and quantities (issue 31), against closed forms:
a spring's stroke end, d_rel's reach distances, the relative angle and rate at
the analysis times, a parachute's line stretch as a campaign quantity, and a
safe distance dispersed per world (each sample judged against its own).

The stack, in vacuum with no gravity: s1 and s2 (100 and 50 kg) 2 mm apart,
unwelded, with a spring on their common axis compressed `STROKE_M`; s3, 10 m
ahead, spun about its z axis by a constant side thrust at its forward end (1 m
ahead of its CG). Nothing else acts.
"""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from sepmj.cli.main import main
from sepmj.core import scenario
from sepmj.sim.nbody.engine import VehicleEngine
from sepmj.uq import pairquantities, quantities, vehicle

M1_KG, M2_KG, M3_KG = 100.0, 50.0, 80.0
K_N_M = 20000.0
STROKE_M = 0.05
D0_M = 2.002  # CG to CG at the start: both CGs 1 m aft of their forward ends
IZZ3_KG_M2 = 35.0
SIDE_N = 100.0  # the side thrust on s3, 1 m ahead of its CG
LEVER_M = 1.0
DT_S = 1.0e-4
TIMES_S = (0.1, 0.25)
REACH_M = (2.2, 2.4)

MU_KG = M1_KG * M2_KG / (M1_KG + M2_KG)
OMEGA_RAD_S = math.sqrt(K_N_M / MU_KG)
T_STROKE_S = 0.5 * math.pi / OMEGA_RAD_S  # the spring's quarter period
V_REL_M_S = STROKE_M * OMEGA_RAD_S  # relative speed after the stroke
ALPHA_RAD_S2 = SIDE_N * LEVER_M / IZZ3_KG_M2

# Semi-implicit Euler (MuJoCo's "euler") moves a crossing by O(dt): a few steps.
TIME_TOL_S = 3 * DT_S
# With a constant torque semi-implicit Euler's rate is exact at the steps (to
# rounding), and its angle, the sum of the rates times dt, leads alpha t^2 / 2 by
# alpha t dt / 2: the angle is checked to twice that lead.
RATE_RTOL = 1.0e-9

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

TAIL = f"""
[[sites]]
name = "s1_top"
body = "s1"
x_m = 0.0
[[sites]]
name = "s2_bottom"
body = "s2"
x_m = 2.0
[[sites]]
name = "s3_tip"
body = "s3"
x_m = 0.0
[[springs]]
name = "k12"
site_a = "s1_top"
site_b = "s2_bottom"
stiffness_n_m = {K_N_M}
compression_m = {STROKE_M}
[[thrusters]]
name = "side"
body = "s3"
site = "s3_tip"
direction = [0.0, 1.0, 0.0]
level_n = {SIDE_N}
tail_off_start_s = 100.0
tail_off_time_constant_s = 1.0
cutoff_time_s = 100.0
[[pairs]]
a = "s1"
b = "s2"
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
timestep_s = {DT_S}
[analysis]
times_after_release_s = [{TIMES_S[0]}, {TIMES_S[1]}]
end_after_release_s = 0.4
trace_interval_s = 0.01
safe_distance_m = 2.3
reach_distances_m = [{REACH_M[0]}, {REACH_M[1]}]
"""


def stack_file(tmp_path, extra: str = ""):
    text = "".join(
        STAGE.format(name=n, mass=m, x=x)
        for n, m, x in (("s1", M1_KG, -2.002), ("s2", M2_KG, 0.0), ("s3", M3_KG, 10.0))
    )
    p = tmp_path / "spring.toml"
    head = 'name = "spring"\ndescription = "a spring and a spun body"\n'
    p.write_text(head + text + TAIL + extra)
    return p


def d_rel_closed(t_s: float) -> float:
    """s1-s2's CG distance, m: the spring's half cosine, then a constant rate."""
    if t_s <= T_STROKE_S:
        return D0_M + STROKE_M * (1 - math.cos(OMEGA_RAD_S * t_s))
    return D0_M + STROKE_M + V_REL_M_S * (t_s - T_STROKE_S)


def reach_closed(d_m: float) -> float:
    """When s1-s2's d_rel reaches d_m (past the stroke), run time s."""
    return T_STROKE_S + (d_m - D0_M - STROKE_M) / V_REL_M_S


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    sc = scenario.load(stack_file(tmp_path_factory.mktemp("pq")))
    return sc, VehicleEngine(sc, 1).run(trace=False)


def test_stroke_end_is_the_quarter_period_of_the_reduced_mass(run):
    sc, res = run
    assert res.stroke_end_s["k12"][0] == pytest.approx(T_STROKE_S, abs=TIME_TOL_S)
    assert any(text == "k12 stroke end" for _, text in res.events)
    q = quantities.parse_quantity("k12:stroke_end", sc)
    assert (q.unit, q.column) == ("s", "stroke_end_s:k12")
    np.testing.assert_array_equal(q.values(vehicle.columns(res)), res.stroke_end_s["k12"])


def test_reach_distances_of_a_constant_relative_velocity(run):
    sc, res = run
    p = res.pair("s1-s2")
    np.testing.assert_array_equal(p.reach_distances_m, REACH_M)
    for j, d in enumerate(REACH_M):
        assert p.t_reach_s[0, j] == pytest.approx(reach_closed(d), abs=TIME_TOL_S)
    q = quantities.parse_quantity("s2-s1:t_reach@2.4", sc)
    assert (q.text, q.index) == ("s1-s2:t_reach@2.4", 1)
    np.testing.assert_array_equal(q.values(vehicle.columns(res)), p.t_reach_s[:, 1])
    for j, t in enumerate(TIMES_S):  # and d_rel itself
        assert p.d_rel_m[0, j] == pytest.approx(d_rel_closed(t), abs=V_REL_M_S * TIME_TOL_S)


def test_relative_angle_and_rate_of_a_constant_torque(run):
    sc, res = run
    spun, still = res.pair("s1-s3"), res.pair("s1-s2")
    for j, t in enumerate(TIMES_S):
        rate = math.degrees(ALPHA_RAD_S2 * t)
        angle = math.degrees(0.5 * ALPHA_RAD_S2 * t * t)
        assert spun.rel_rate_deg_s[0, j] == pytest.approx(rate, rel=RATE_RTOL)
        lead = math.degrees(0.5 * ALPHA_RAD_S2 * t * DT_S)
        assert spun.rel_angle_deg[0, j] == pytest.approx(angle, abs=2 * lead)
        # the spring acts on the common axis: no turn at all
        assert still.rel_angle_deg[0, j] == pytest.approx(0.0, abs=1e-9)
        assert still.rel_rate_deg_s[0, j] == pytest.approx(0.0, abs=1e-9)
    q = quantities.parse_quantity("s1-s3:rel_rate@0.25", sc)
    assert (q.unit, q.index) == ("deg/s", 1)
    np.testing.assert_array_equal(q.values(vehicle.columns(res)), spun.rel_rate_deg_s[:, 1])


def test_batch_equals_the_plain_loop_with_the_new_outputs(tmp_path):
    sc = scenario.load(stack_file(tmp_path))
    ov = {"springs.k12.stiffness_n_m": np.array([18000.0, 22000.0])}
    a = VehicleEngine(sc, 2, ov).run(trace=False)
    b = VehicleEngine(sc, 2, ov, loop=True).run(trace=False)
    np.testing.assert_array_equal(a.stroke_end_s["k12"], b.stroke_end_s["k12"])
    for pa, pb in zip(a.pairs, b.pairs, strict=True):
        for f in ("rel_angle_deg", "rel_rate_deg_s", "t_reach_s", "t_reach_safe_s"):
            np.testing.assert_array_equal(getattr(pa, f), getattr(pb, f))


def test_every_quantity_is_listed_and_the_grammar_refuses_unknown_ones(run):
    from sepmj.core.errors import SepmjError

    sc, _ = run
    texts = [q.text for q in pairquantities.pair_quantities(sc)]
    for t in ("s1-s2:rel_angle@0.1", "s1-s3:rel_rate@0.25", "s1-s2:t_reach@2.2",
              "k12:stroke_end"):  # fmt: skip
        assert t in texts
    with pytest.raises(SepmjError, match="not a reach distance"):
        quantities.parse_quantity("s1-s2:t_reach@3", sc)
    with pytest.raises(SepmjError, match="not a spring"):
        quantities.parse_quantity("k99:stroke_end", sc)
    with pytest.raises(SepmjError, match="not a parachute"):
        quantities.parse_quantity("k12:line_stretch", sc)


def test_line_stretch_is_a_campaign_quantity():
    sc = scenario.load("paper-vehicle", ['integration.engine="general"',
                                         "analysis.times_after_release_s=[0.6]",
                                         "analysis.end_after_release_s=0.8"])  # fmt: skip
    res = VehicleEngine(sc, 1).run(trace=False)
    q = quantities.parse_quantity("parachute:line_stretch", sc)
    t = q.values(vehicle.columns(res))
    assert np.isfinite(t[0]) and t[0] > 0.6  # after its ejection at +0.6 s
    np.testing.assert_array_equal(t, res.line_stretch_s["parachute"])


# ------------------------------------------------ a safe distance per world

DISPERSED = """
[[dispersions]]
path = "analysis.safe_distance_m"
law = "uniform"
half_width = 0.15
[[dispersions]]
path = "pairs.s1-s3.safe_distance_m"
nominal = 10.2
law = "uniform"
half_width = 0.05
"""


def _csv(path) -> dict[str, np.ndarray]:
    with path.open(newline="") as f:
        rows = list(csv.DictReader(f))
    return {k: np.array([r[k] for r in rows]) for k in rows[0]}


def test_a_dispersed_safe_distance_judges_each_sample_by_its_own(tmp_path, capsys):
    out = tmp_path / "mc"
    f = stack_file(tmp_path, DISPERSED)
    assert main(["mc", str(f), "--runs", "12", "--out", str(out)]) == 0, capsys.readouterr().err
    s = _csv(out / "samples.csv")
    safe = s["in:analysis.safe_distance_m"].astype(float)
    assert np.ptp(safe) > 0.1  # it varies
    np.testing.assert_array_equal(s["s1-s2.safe_distance_m"].astype(float), safe)
    np.testing.assert_array_equal(
        s["s1-s3.safe_distance_m"].astype(float), s["in:pairs.s1-s3.safe_distance_m"].astype(float)
    )
    reach = s["s1-s2.t_reach_safe_s"].astype(float)
    for k in range(len(safe)):  # each sample's own safe distance, in closed form
        assert reach[k] == pytest.approx(reach_closed(safe[k]), abs=TIME_TOL_S)
    st = json.loads((out / "stats.json").read_text())
    for t in TIMES_S:
        d = s[f"s1-s2.d_rel_m@{t:g}"].astype(float)
        unsafe = d < safe
        np.testing.assert_array_equal(unsafe, reach > t)  # d_rel grows: the same verdict
        assert st["pairs"]["s1-s2"]["p_unsafe"][f"{t:g}"]["p"] == pytest.approx(unsafe.mean())
    assert 0 < np.mean(reach > TIMES_S[1]) < 1  # both verdicts occur at +0.25 s


def test_a_safe_event_reads_each_sample_s_safe_distance(tmp_path):
    sc = scenario.load(stack_file(tmp_path, DISPERSED))
    safe = np.array([2.2, 2.3, 2.4])
    res = VehicleEngine(sc, 3, {"analysis.safe_distance_m": safe}).run(trace=False)
    cols = vehicle.columns(res)
    ev = quantities.parse_event("s1-s2:d_rel@0.25<safe", sc, [d.path for d in sc.dispersions])
    d = res.pair("s1-s2").d_rel_m[:, 1]
    np.testing.assert_allclose(ev.margin(cols), d - safe, rtol=0, atol=1e-12)


def test_fosm_unsafe_is_the_normal_law_of_the_margin_to_its_own_safe_distance(tmp_path):
    """With only the safe distances dispersed, d_rel is the same at every FOSM
    point: the margin d_rel - safe has the safe distance's sigma, and P(unsafe)
    is the normal law's P(safe > d_rel)."""
    from scipy.stats import norm

    sc = scenario.load(stack_file(tmp_path, DISPERSED))
    st = vehicle.run_fosm(sc)
    e = st["pairs"]["s1-s2"]
    sigma = 0.15 / math.sqrt(3)  # the uniform law's half width 0.15 m
    assert e["safe_distance"]["mean"] == pytest.approx(2.3, abs=1e-12)
    assert e["safe_distance"]["std"] == pytest.approx(sigma, rel=1e-9)
    for t in TIMES_S:
        d = e["d_rel_m"][f"{t:g}"]["mean"]
        assert e["d_rel_m"][f"{t:g}"]["std"] == pytest.approx(0.0, abs=1e-12)
        p = norm.cdf((2.3 - d) / sigma)
        assert e["p_unsafe"][f"{t:g}"]["p"] == pytest.approx(p, rel=1e-9, abs=1e-15)


def test_paper_vehicle_runs_its_own_dispersions_on_the_general_engine(tmp_path, capsys):
    """paper-vehicle disperses its safe distance; on the general engine each
    sample reaches its own (the command was refused before issue 31)."""
    out = tmp_path / "mc"
    args = ["mc", "paper-vehicle", "--runs", "4", "--out", str(out),
            "--set", 'integration.engine="general"',
            "--set", "analysis.times_after_release_s=[0.6]",
            "--set", "analysis.end_after_release_s=0.6"]  # fmt: skip
    assert main(args) == 0, capsys.readouterr().err
    s = _csv(out / "samples.csv")
    safe = s["in:analysis.safe_distance_m"].astype(float)
    np.testing.assert_array_equal(s["booster-payload.safe_distance_m"].astype(float), safe)
    assert len(set(safe.tolist())) == 4
    st = json.loads((out / "stats.json").read_text())
    assert st["pairs"]["booster-payload"]["safe_distance"]["n"] == 4


def test_attitude_on_the_clock_of_each_pair_s_opening(tmp_path):
    """times_relative_to = "open": the angle and rate are read at each pair's
    own times (a welded pair opens at its weld's release), the same as on the
    run's clock shifted by the opening."""
    weld = '\n[[welds]]\nname = "w13"\nbody_a = "s1"\nbody_b = "s3"\nrelease_time_s = 0.1\n'
    f = stack_file(tmp_path, weld)
    sets = ["analysis.times_after_release_s=[0.05, 0.2]", "analysis.end_after_release_s=0.4"]
    rel = VehicleEngine(scenario.load(f, [*sets, 'analysis.times_relative_to="open"']), 1)
    run_clock = ["analysis.times_after_release_s=[0.15, 0.3]", "analysis.end_after_release_s=0.4"]
    ref = VehicleEngine(scenario.load(f, run_clock), 1)
    a, b = rel.run(trace=False).pair("s1-s3"), ref.run(trace=False).pair("s1-s3")
    assert a.opened_time_s[0] == pytest.approx(0.1, abs=DT_S)
    assert np.all(np.isfinite(a.rel_rate_deg_s)) and np.all(a.rel_rate_deg_s > 0)
    np.testing.assert_allclose(a.rel_angle_deg, b.rel_angle_deg, rtol=1e-9)
    np.testing.assert_allclose(a.rel_rate_deg_s, b.rel_rate_deg_s, rtol=1e-9)
