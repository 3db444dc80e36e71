"""Mechanisms a team asks for next (issue "One engine for every vehicle"): a
thruster that burns propellant (the rocket equation), and a hinge with a
torsional spring, a damper and a torque-angle table (the oscillator)."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
from scipy import integrate
from scipy.spatial.transform import Rotation

from sepmj.core import scenario, vpropellant
from sepmj.core.errors import ScenarioError, SepmjError
from sepmj.sim.nbody.engine import VehicleEngine

G0 = 9.80665

# Two bodies in vacuum, no gravity, a weld that lets go at once; the lower one,
# 100 kg wet, carries 60 kg of propellant at station 1.2 m (its wet CG at 1.0 m)
# and a motor at its base pushing aft, along its axis through its CG.
ROCKET = """
name = "rocket"
description = "a stage that burns its propellant"
[[bodies]]
name = "lower"
mass_kg = 100.0
x_cg_m = 1.0
ixx_kg_m2 = 2.0
iyy_kg_m2 = 30.0
izz_kg_m2 = 30.0
[bodies.geometry]
length_m = 2.0
diameter_m = 0.4
[bodies.placement]
x_m = -2.002
[[bodies]]
name = "upper"
mass_kg = 50.0
x_cg_m = 0.8
ixx_kg_m2 = 1.0
iyy_kg_m2 = 10.0
izz_kg_m2 = 10.0
[bodies.geometry]
length_m = 2.0
diameter_m = 0.4
[[sites]]
name = "tank"
body = "lower"
x_m = 1.2
[[welds]]
name = "clamp"
body_a = "lower"
body_b = "upper"
release_time_s = 0.0
[[thrusters]]
name = "motor"
body = "lower"
site = "lower_base"
direction = [-1.0, 0.0, 0.0]
propellant_kg = 60.0
propellant_site = "tank"
propellant_diameter_m = 0.3
propellant_length_m = 0.5
{law}
[[pairs]]
a = "lower"
b = "upper"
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
times_after_release_s = [{end}]
end_after_release_s = {end}
trace_interval_s = 0.01
"""

THRUST_N = 4000.0
ISP_S = 20.0
BURN_S = 60.0 * ISP_S * G0 / THRUST_N  # the whole 60 kg at 4 kN and 20 s


def _rocket(tmp_path, law: str, end: float = 3.2, *sets: str):
    f = tmp_path / "rocket.toml"
    f.write_text(ROCKET.replace("{law}", law).replace("{end}", str(end)))
    return scenario.load(f, list(sets))


ISP_LAW = f"time_s = [0.0, {BURN_S!r}]\nthrust_n = [{THRUST_N}, {THRUST_N}]\nisp_s = {ISP_S}\n"


def _axial(res, body: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """The body's CoM speed along -x (T,) and its CG's body-frame x from the frame
    origin, the wet CG (T,)."""
    tr = res.trace
    v = -tr["vel_m_s"][:, 0, body, 0]
    rot = Rotation.from_quat(tr["quat_wxyz"][:, 0, body], scalar_first=True)
    off = rot.inv().apply(tr["pos_m"][:, 0, body] - tr["origin_m"][:, 0, body])
    return v, off[:, 0]


# The rocket equation's delta-v, to the 0.1%. The engine's is exact for
# each step's impulse, with the mass at the step's midpoint (second order:
# measured -1e-8 relative at 1 ms steps), so 0.1% is a wide margin for what the
# issue asks.
ROCKET_DV_RTOL = 1e-3
# CG offsets from the body-frame origin: round-off of the mass properties, m.
CG_ATOL_M = 1e-9


def test_rocket_equation_at_constant_isp(tmp_path):
    sc = _rocket(tmp_path, ISP_LAW)
    res = VehicleEngine(sc, 1).run()
    v, off = _axial(res)
    dv = ISP_S * G0 * math.log(100.0 / 40.0)
    assert v[-1] == pytest.approx(dv, rel=ROCKET_DV_RTOL)
    # burnt out: the dry CG, (100 * 1.0 - 60 * 1.2) / 40 = 0.7 m, 0.3 m forward of the wet one
    assert off[-1] == pytest.approx(0.3, abs=CG_ATOL_M)
    assert off[0] == pytest.approx(0.0, abs=1e-3)  # full at the start (its first half step)


# A thrust table with a mass-flow table beside it (the exhaust speed varies):
# against dv = int F / m dt with m(t) = m0 - int mdot (scipy's quadrature, to
# 1e-12), to 0.1% as the rocket equation (measured 3e-9).
MASS_FLOW_DV_RTOL = 1e-3


def test_thrust_and_mass_flow_tables_keep_the_momentum_books(tmp_path):
    ts, fs, ms = [0.0, 0.5, 1.5, 2.0], [0.0, 3000.0, 3000.0, 1000.0], [0.0, 10.0, 25.0, 5.0]
    law = f"time_s = {ts}\nthrust_n = {fs}\nmass_flow_kg_s = {ms}\nstart_time_s = 0.2\n"
    sc = _rocket(tmp_path, law, 2.5)
    res = VehicleEngine(sc, 1).run()
    v, off = _axial(res)

    def used(t):
        return float(vpropellant.table_integral(t, ts, ms))

    def accel(t):
        return np.interp(t, ts, fs) / (100.0 - used(t))

    dv, _ = integrate.quad(accel, 0.0, 2.0, points=ts[1:-1], epsabs=0, epsrel=1e-12)
    assert v[-1] == pytest.approx(dv, rel=MASS_FLOW_DV_RTOL)
    burnt = used(2.0)  # 32.5 kg of the 60
    left = 60.0 - burnt
    cg = (40.0 * 0.7 + left * 1.2) / (40.0 + left)
    assert off[-1] == pytest.approx(1.0 - cg, abs=CG_ATOL_M)


# Venting (a mass flow, no thrust) from a pitching body: the propellant leaves
# at the tank with the tank's velocity, so the body's momentum plus what the
# vented mass carried is constant. Against the momentum the body's CG velocity
# changes by (29 kg m/s here): first order, the CG being read at the step's
# midpoint mass and the vented momentum summed from the trace (measured 1.7e-4
# at 1 ms, 8.6e-5 at 0.5 ms): 1e-3. (A "simple" MuJoCo body, diagonal mass
# matrix, drifted 1e-2 and did not converge: `build.GENERAL_IPOS_M`.)
VENT_MOMENTUM_RTOL = 1e-3


def test_venting_from_a_turning_body_keeps_the_momentum_books(tmp_path):
    law = "time_s = [0.0, 1.0]\nthrust_n = [0.0, 0.0]\nmass_flow_kg_s = [60.0]\n"
    sets = ["separation.pitch_rate_deg_s=30", "analysis.trace_interval_s=0.001"]
    tr = VehicleEngine(_rocket(tmp_path, law, 1.2, *sets), 1).run().trace
    t, v, p = tr["t_s"][:, 0], tr["vel_m_s"][:, 0, 0], tr["pos_m"][:, 0, 0]
    rot = Rotation.from_quat(tr["quat_wxyz"][:, 0, 0], scalar_first=True)
    tank = tr["origin_m"][:, 0, 0] + rot.apply([1.0 - 1.2, 0.0, 0.0])
    v_tank = v + np.cross(rot.apply(tr["rates_rad_s"][:, 0, 0]), tank - p)
    m = 100.0 - 60.0 * np.clip(t, 0.0, 1.0)
    vented = np.cumsum(-np.diff(m)[:, None] * 0.5 * (v_tank[1:] + v_tank[:-1]), axis=0)
    books = m[1:, None] * v[1:] + vented - m[0] * v[0]
    change = np.linalg.norm(m[-1] * v[-1] - m[0] * v[0])
    assert change > 20.0  # the CG's velocity does change as it moves in the turning body
    assert np.max(np.linalg.norm(books, axis=1)) < VENT_MOMENTUM_RTOL * change


def test_mass_properties_full_and_empty_are_the_wet_and_the_dry():
    tank = (60.0, 1.2, (0.675, 1.5875, 1.5875))
    m, x, i = vpropellant.dry(100.0, 1.0, (2.0, 30.0, 30.0), [tank])
    assert (m, x) == pytest.approx((40.0, 0.7))
    # about the dry CG: 30 - (1.5875 + 60 * 0.2^2) - 40 * 0.3^2
    assert i == pytest.approx((2.0 - 0.675, 30.0 - 1.5875 - 2.4 - 3.6, 30.0 - 1.5875 - 2.4 - 3.6))
    full = vpropellant.wet(m, x, i, [(60.0, 60.0, 1.2, tank[2])])
    assert full[0] == pytest.approx(100.0) and full[1] == pytest.approx(1.0)
    assert full[2] == pytest.approx((2.0, 30.0, 30.0), rel=1e-12)
    empty = vpropellant.wet(m, x, i, [(0.0, 60.0, 1.2, tank[2])])
    assert empty[0] == pytest.approx(40.0) and empty[2] == pytest.approx(i)


def test_the_mass_in_mujoco_follows_the_propellant(tmp_path):
    """The per-world model fields at a step: the mass at the step's midpoint."""
    from sepmj.sim.nbody import propellant

    sc = _rocket(tmp_path, ISP_LAW, 3.2)
    eng = VehicleEngine(sc, 2, {"thrusters.motor.isp_s": np.array([20.0, 25.0])})
    sim = eng._sim()
    thr = eng._thrusters()
    burns = propellant.Burns(eng, sim, thr, eng._pack(eng._bodies(), thr, eng._hinges(),
                                                      eng._env())["bodies"][1])  # fmt: skip
    t, dt = 1.0, 0.001
    for k in range(int(round(t / dt)) + 1):
        burns.update(k * dt, dt)
    mid = t + dt / 2
    i = eng.compiled.body["lower"]
    left = 60.0 - THRUST_N * mid / (np.array([20.0, 25.0]) * G0)
    np.testing.assert_allclose(sim.field("body_mass")[:, i], 40.0 + left, rtol=1e-12)
    np.testing.assert_allclose(sim.field("body_subtreemass")[:, i], 40.0 + left, rtol=1e-12)
    x = (40.0 * 0.7 + left * 1.2) / (40.0 + left)
    np.testing.assert_allclose(sim.field("body_ipos")[:, i, 0], 1.0 - x, rtol=1e-9)
    iyy = 22.4125 + 40.0 * (0.7 - x) ** 2 + left / 60.0 * 1.5875 + left * (1.2 - x) ** 2
    np.testing.assert_allclose(sim.field("body_inertia")[:, i, 1], iyy, rtol=1e-12)


def test_burn_batch_equals_the_loop(tmp_path):
    sc = _rocket(tmp_path, ISP_LAW, 0.5)
    ov = {"thrusters.motor.isp_s": np.array([20.0, 22.0]),
          "thrusters.motor.propellant_kg": np.array([60.0, 55.0])}  # fmt: skip
    a = VehicleEngine(sc, 2, ov).run()
    b = VehicleEngine(sc, 2, ov, loop=True).run()
    for key in ("pos_m", "vel_m_s", "quat_wxyz"):
        np.testing.assert_array_equal(a.trace[key], b.trace[key])
    assert not np.array_equal(a.trace["vel_m_s"][:, 0], a.trace["vel_m_s"][:, 1])


@pytest.mark.parametrize(
    ("law", "sets", "key", "reason"),
    [
        (ISP_LAW, ["thrusters.motor.propellant_kg=100"], "thrusters.motor.propellant_kg",
         "dry mass"),
        (ISP_LAW, ["thrusters.motor.propellant_kg=50"], "thrusters.motor.propellant_kg",
         "more than the 50.0 kg"),
        (ISP_LAW + "mass_flow_kg_s = [1.0]\n", [], "thrusters.motor.isp_s", "not both"),
        ("time_s = [0.0, 1.0, 2.0]\nthrust_n = [1.0, 1.0, 1.0]\nmass_flow_kg_s = [1.0, 2.0]\n",
         [], "thrusters.motor.mass_flow_kg_s", "one per time_s"),
        (ISP_LAW, ["thrusters.motor.propellant_site=\"upper_nose\""],
         "thrusters.motor.propellant_site", "must be a site of 'lower'"),
        (ISP_LAW, ["sites.tank.y_m=0.1"], "thrusters.motor.propellant_site", "axis"),
        (ISP_LAW, ["bodies.lower.iyy_kg_m2=6", "bodies.lower.izz_kg_m2=6"],
         "thrusters.motor.propellant_kg", "dry inertia"),
        (ISP_LAW, ["thrusters.motor.propellant_inertia_kg_m2=[1, 1, 1]"],
         "thrusters.motor.propellant_inertia_kg_m2", "not both"),
        ("level_n = 100.0\nmass_flow_kg_s = [1.0]\n", [], "thrusters.motor.cutoff_time_s",
         "cutoff_time_s"),
        (ISP_LAW, ["bodies.lower.dof=3"], "thrusters.motor.propellant_kg", "6-DOF"),
    ],
)  # fmt: skip
def test_a_burn_that_does_not_fit_is_refused(tmp_path, law, sets, key, reason):
    with pytest.raises(ScenarioError) as e:
        _rocket(tmp_path, law, 3.2, *sets)
    assert e.value.key == key and reason in e.value.reason


def test_views_draw_a_burning_body_from_its_frame_origin(tmp_path):
    """The drawing places the geometry at the frame origin; the CG moves off it."""
    from sepmj.views import vehicle

    res = VehicleEngine(_rocket(tmp_path, ISP_LAW, 1.0), 1).run()
    _, _, _, trace, _ = vehicle.from_result(res)
    np.testing.assert_array_equal(trace["pos_m"], res.trace["origin_m"][:, 0])
    assert np.max(np.abs(trace["pos_m"][:, 0] - res.trace["pos_m"][:, 0, 0])) > 0.05


def test_isp_without_propellant_is_refused(tmp_path):
    law = "time_s = [0.0, 1.0]\nthrust_n = [1.0, 1.0]\nisp_s = 200.0\n"
    with pytest.raises(ScenarioError) as e:
        _rocket(tmp_path, law, 1.0, "thrusters.motor.propellant_kg=0")
    assert e.value.key == "thrusters.motor.isp_s" and "propellant_kg > 0" in e.value.reason


def test_a_dispersed_burn_past_its_propellant_is_refused(tmp_path):
    sc = _rocket(tmp_path, ISP_LAW, 0.5)
    with pytest.raises(SepmjError, match="world 1"):
        VehicleEngine(sc, 2, {"thrusters.motor.scale": np.array([1.0, 1.1])}).run()


def test_a_bad_burn_exits_2_naming_file_and_key(tmp_path):
    f = tmp_path / "rocket.toml"
    f.write_text(ROCKET.replace("{law}", ISP_LAW).replace("{end}", "1.0"))
    r = subprocess.run(
        [sys.executable, "-m", "sepmj", "simulate", str(f), "--out", str(tmp_path / "o"),
         "--set", "thrusters.motor.propellant_kg=50"],
        capture_output=True, text=True,
    )  # fmt: skip
    assert r.returncode == 2
    assert "rocket.toml" in r.stderr and "thrusters.motor.propellant_kg" in r.stderr
    assert "Traceback" not in r.stderr


# A panel on a hinge of a massive base (1e6 kg, 1e8 kg m^2: fixed), its pin 1 m
# from its CG: I_pin = Izz + m d^2 = 7 + 20 = 27 kg m^2.
HINGE = """
name = "hinge"
description = "a panel on a torsional spring"
[[bodies]]
name = "base"
mass_kg = 1.0e6
x_cg_m = 1.0
ixx_kg_m2 = 1.0e8
iyy_kg_m2 = 1.0e8
izz_kg_m2 = 1.0e8
[bodies.geometry]
length_m = 2.0
diameter_m = 1.0
[[bodies]]
name = "panel"
mass_kg = 20.0
x_cg_m = 1.0
ixx_kg_m2 = 1.0
iyy_kg_m2 = 7.0
izz_kg_m2 = 7.0
[bodies.geometry]
shape = "box"
length_m = 2.0
diameter_m = 0.1
[bodies.placement]
x_m = 2.2
y_m = 1.0
[[sites]]
name = "pivot"
body = "panel"
x_m = 2.0
[[joints]]
name = "hinge"
body = "panel"
parent = "base"
site = "pivot"
axis = [0.0, 0.0, 1.0]
{law}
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
timestep_s = 0.0005
[analysis]
times_after_release_s = [3.0]
end_after_release_s = 3.0
trace_interval_s = 0.005
"""
I_PIN = 27.0
OMEGA = 2 * math.pi  # a period of 1 s
K_SPRING = I_PIN * OMEGA**2
THETA0_DEG = 20.0  # the spring's free angle: the panel starts 20 deg from it, at rest


def _hinge(tmp_path, law: str, n: int = 1, overrides=None, loop: bool = False):
    f = tmp_path / "hinge.toml"
    f.write_text(HINGE.replace("{law}", law))
    res = VehicleEngine(scenario.load(f), n, overrides, loop=loop).run()
    tr = res.trace
    base, panel = (Rotation.from_quat(tr["quat_wxyz"][:, 0, k], scalar_first=True) for k in (0, 1))
    rel = base.inv() * panel
    return tr["t_s"][:, 0], np.degrees(rel.as_rotvec()[:, 2]), res


# The 1% over three periods, of the swing's amplitude. Semi-implicit
# Euler starts the velocity half a step late, a phase error of omega dt / 2 =
# 1.6e-3 (it halves with the step: measured 3.3e-3, 1.7e-3, 0.9e-3 at 1, 0.5,
# 0.25 ms); the damper taken at the step's start adds to it (measured 4.2e-3).
HINGE_OSC_RTOL = 1e-2


def test_hinge_spring_against_the_undamped_oscillator(tmp_path):
    t, th, _ = _hinge(tmp_path, f"stiffness_n_m_rad = {K_SPRING!r}\nfree_angle_deg = {THETA0_DEG}")
    expect = THETA0_DEG * (1 - np.cos(OMEGA * t))
    assert np.max(np.abs(th - expect)) < HINGE_OSC_RTOL * THETA0_DEG


def test_hinge_spring_and_damper_against_the_damped_oscillator(tmp_path):
    zeta = 0.1
    c = 2 * zeta * math.sqrt(K_SPRING * I_PIN)
    law = f"stiffness_n_m_rad = {K_SPRING!r}\nfree_angle_deg = {THETA0_DEG}\n"
    t, th, _ = _hinge(tmp_path, law + f"damping_n_m_s_rad = {c!r}")
    wd = OMEGA * math.sqrt(1 - zeta**2)
    phase = np.cos(wd * t) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * t)
    decay = np.exp(-zeta * OMEGA * t) * phase
    expect = THETA0_DEG * (1 - decay)
    assert np.max(np.abs(th - expect)) < HINGE_OSC_RTOL * THETA0_DEG


# A torque-angle table that is the spring's own line, within its angles: the
# same motion to round-off (the same torque, summed in another order; measured
# 3e-13 deg over 6,000 steps).
TABLE_SPRING_ATOL_DEG = 1e-9


def test_a_torque_table_on_the_spring_line_is_the_spring(tmp_path):
    k = K_SPRING * math.pi / 180  # N m/deg
    spring = f"stiffness_n_m_rad = {K_SPRING!r}\nfree_angle_deg = {THETA0_DEG}"
    ends = f"[{k * (THETA0_DEG + 90)!r}, {k * (THETA0_DEG - 90)!r}]"
    table = f"torque_angle_deg = [-90.0, 90.0]\ntorque_angle_n_m = {ends}"
    _, a, _ = _hinge(tmp_path, spring)
    _, b, _ = _hinge(tmp_path, table)
    np.testing.assert_allclose(b, a, rtol=0, atol=TABLE_SPRING_ATOL_DEG)


def test_hinge_spring_batch_equals_the_loop(tmp_path):
    ov = {"joints.hinge.stiffness_n_m_rad": np.array([K_SPRING, 2 * K_SPRING]),
          "joints.hinge.damping_n_m_s_rad": np.array([0.0, 10.0])}  # fmt: skip
    law = f"stiffness_n_m_rad = {K_SPRING!r}\nfree_angle_deg = {THETA0_DEG}"
    *_, a = _hinge(tmp_path, law, 2, ov)
    *_, b = _hinge(tmp_path, law, 2, ov, loop=True)
    for key in ("pos_m", "quat_wxyz", "rates_rad_s"):
        np.testing.assert_array_equal(a.trace[key], b.trace[key])


@pytest.mark.parametrize(
    ("law", "key", "reason"),
    [
        ("torque_angle_deg = [10.0, 0.0]\ntorque_angle_n_m = [1.0, 2.0]",
         "joints.hinge.torque_angle_deg", "increasing"),
        ("torque_angle_deg = [0.0, 10.0]\ntorque_angle_n_m = [1.0]",
         "joints.hinge.torque_angle_n_m", "one per angle"),
        ("torque_angle_n_m = [1.0, 2.0]", "joints.hinge.torque_angle_deg", "increasing"),
        ('kind = "ball"\nstiffness_n_m_rad = 10.0', "joints.hinge.stiffness_n_m_rad",
         "only a hinge"),
    ],
)  # fmt: skip
def test_a_bad_hinge_torque_is_refused(tmp_path, law, key, reason):
    f = tmp_path / "hinge.toml"
    f.write_text(HINGE.replace("{law}", law))
    with pytest.raises(ScenarioError) as e:
        scenario.load(f)
    assert e.value.key == key and reason in e.value.reason


def test_a_free_angle_without_a_spring_is_refused(tmp_path):
    f = tmp_path / "hinge.toml"
    f.write_text(HINGE.replace("{law}", "free_angle_deg = 10.0"))
    with pytest.raises(ScenarioError) as e:
        scenario.load(f)
    assert e.value.key == "joints.hinge.free_angle_deg"
    assert "stiffness_n_m_rad > 0" in e.value.reason


def test_a_dispersed_value_no_burn_reads_is_refused(tmp_path):
    law = "time_s = [0.0, 1.0]\nthrust_n = [10.0, 10.0]\nmass_flow_kg_s = [1.0]\n"
    sc = _rocket(tmp_path, law, 0.1)
    with pytest.raises(SepmjError, match="mass_flow_kg_s"):
        VehicleEngine(sc, 2, {"thrusters.motor.isp_s": np.array([200.0, 210.0])}).run()


def test_a_dispersed_stiffness_on_a_plain_hinge_acts(tmp_path):
    """A hinge with no spring in the file, a stiffness per world: the spring acts."""
    ov = {"joints.hinge.stiffness_n_m_rad": np.array([0.0, K_SPRING])}
    t, _, res = _hinge(tmp_path, "torque_n_m = 10.0", 2, ov)
    rot = [Rotation.from_quat(res.trace["quat_wxyz"][:, w, 1], scalar_first=True) for w in (0, 1)]
    th = [np.degrees(r.as_rotvec()[:, 2]) for r in rot]
    # world 0 turns on (10 N m, no spring); world 1 swings between 0 and 2 x 10 / k
    # rad (measured 1.9% over: the semi-implicit Euler recurrence alone gives 2x to
    # 1e-8, so we put it on the soft pins taking up a torque switched on at t = 0)
    assert th[0][-1] == pytest.approx(math.degrees(0.5 * 10.0 / I_PIN * 3.0**2), rel=1e-2)
    assert np.max(th[1]) == pytest.approx(2 * math.degrees(10.0 / K_SPRING), rel=0.05)
