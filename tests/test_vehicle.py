"""The vehicle format and its engine (issue "Any vehicle"): closed forms,
conservation, batch = loop, the compiled force pass = its numpy reference."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from sepmj.core import scenario
from sepmj.core.errors import ScenarioError
from sepmj.sim.nbody import forces, kernel, proximity
from sepmj.sim.nbody.engine import VehicleEngine

VACUUM = [
    "environment.atmosphere=false",
    "environment.gravity=false",
    "environment.earth_rotation=false",
    "environment.wind=false",
]


def _load(name: str, *sets: str):
    return scenario.load(name, list(sets))


def _masses(sc) -> np.ndarray:
    return np.array([b.mass_kg for b in sc.bodies])


def _momenta(res, sc) -> tuple[np.ndarray, np.ndarray]:
    """Total linear momentum (T, 3) and angular momentum about the system CG (T, 3)."""
    tr = res.trace
    m = _masses(sc)
    pos, vel = tr["pos_m"][:, 0], tr["vel_m_s"][:, 0]  # (T, B, 3)
    p = np.einsum("b,tbi->ti", m, vel)
    cg = np.einsum("b,tbi->ti", m, pos) / m.sum()
    v_cg = p / m.sum()
    h = np.einsum("b,tbi->ti", m, np.cross(pos - cg[:, None], vel - v_cg[:, None]))
    for k, b in enumerate(sc.bodies):
        if b.dof != 6:
            continue
        rot = Rotation.from_quat(tr["quat_wxyz"][:, 0, k], scalar_first=True)
        spin = np.array([b.ixx_kg_m2, b.iyy_kg_m2, b.izz_kg_m2]) * tr["rates_rad_s"][:, 0, k]
        h += rot.apply(spin)
    return p, h


# Momentum is exchanged only through MuJoCo's equal-and-opposite internal forces
# (tendons, equality constraints, contacts), so it is kept to round-off: 1e-9 of
# the total over a few thousand steps is ~1e4 float64 ulps of headroom.
LINEAR_MOMENTUM_RTOL = 1e-9
# Angular momentum: MuJoCo's soft equality constraints let the two anchors of a
# weld or hinge pin part by the constraint's violation (~1e-6 m here), so the
# pair of pin forces has a small moment arm; with the steps' semi-implicit
# Euler on rotation, 1e-6 of the largest angular momentum a body carries
# (orbital about the CG included) bounds the drift measured (~1e-8).
ANGULAR_MOMENTUM_RTOL = 1e-6


@pytest.mark.slow
@pytest.mark.parametrize("name", ["staging", "fairing", "strapon"])
def test_momentum_conserved_with_only_mechanisms_acting(name):
    thrusters = [t.name for t in _load(name).thrusters]
    # an internal torque at every hinge, so the mechanisms work against each other
    torques = [f"joints.{j.name}.torque_n_m=20000" for j in _load(name).joints if j.kind == "hinge"]
    ends = ["analysis.end_after_release_s=1.0", "analysis.times_after_release_s=[1.0]"]
    sc = _load(name, *VACUUM, *[f"thrusters.{t}.scale=0" for t in thrusters], *torques, *ends)
    res = VehicleEngine(sc, 1).run()
    p, h = _momenta(res, sc)
    assert np.max(np.linalg.norm(p - p[0], axis=1)) <= LINEAR_MOMENTUM_RTOL * np.linalg.norm(p[0])
    # the scale of angular momentum: each body's own, orbital about the CG included
    tr, m = res.trace, _masses(sc)
    cg = np.einsum("b,tbi->ti", m, tr["pos_m"][:, 0]) / m.sum()
    arm = np.linalg.norm(tr["pos_m"][:, 0] - cg[:, None], axis=2)
    speed = np.linalg.norm(tr["vel_m_s"][:, 0] - (p / m.sum())[:, None], axis=2)
    scale = max(float(np.max(m * arm * speed)), float(np.max(np.abs(h))))
    assert np.max(np.linalg.norm(h - h[0], axis=1)) <= ANGULAR_MOMENTUM_RTOL * scale


SPRING = """
name = "springs"
description = "two bodies, a spring"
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
nose = "cone"
nose_length_m = 0.5
[[sites]]
name = "seat_lower"
body = "lower"
x_m = 0.0
[[sites]]
name = "seat_upper"
body = "upper"
x_m = 2.0
[[welds]]
name = "clamp"
body_a = "lower"
body_b = "upper"
release_time_s = 0.0
[[springs]]
name = "s1"
site_a = "seat_lower"
site_b = "seat_upper"
stiffness_n_m = 20000.0
compression_m = 0.05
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
timestep_s = 0.0005
[analysis]
times_after_release_s = [0.5]
end_after_release_s = 0.5
"""


@pytest.fixture
def spring_file(tmp_path):
    p = tmp_path / "springs.toml"
    p.write_text(SPRING)
    return p


# The stroke lasts a quarter period, 64 ms: 128 steps of 0.5 ms. Semi-implicit
# Euler on a linear spring keeps a modified energy, off by O(dt omega / 2) =
# 6e-3 at most within a period and far less at the stroke's end, where the
# spring lets go (measured 7e-5 at 1 ms): 5e-4 relative.
SPRING_VREL_RTOL = 5e-4


def test_spring_separation_in_vacuum(spring_file):
    sc = scenario.load(spring_file)
    res = VehicleEngine(sc, 1).run()
    mu = 100.0 * 50.0 / 150.0
    omega = math.sqrt(20000.0 / mu)
    v_rel = 0.05 * omega  # all the spring's energy into relative motion
    v = res.trace["vel_m_s"][-1, 0]
    assert v[1, 0] - v[0, 0] == pytest.approx(v_rel, rel=SPRING_VREL_RTOL)
    # d_rel at 0.5 s: CGs 2.202 m apart, the 5 cm stroke over a quarter period,
    # then free flight; to the step's O(dt v_rel) = 1 mm
    stroke_s = math.pi / 2 / omega
    d = 2.202 + 0.05 + v_rel * (0.5 - stroke_s)
    p = res.pairs[0]
    assert p.d_rel_m[0, 0] == pytest.approx(d, abs=2e-3)
    assert not p.recontact[0]


def test_batch_equals_the_plain_loop(spring_file):
    sc = scenario.load(spring_file, ["analysis.end_after_release_s=0.1",
                                     "analysis.times_after_release_s=[0.1]"])  # fmt: skip
    ov = {"springs.s1.stiffness_n_m": np.array([15000.0, 20000.0, 25000.0]),
          "bodies.upper.mass_kg": np.array([45.0, 50.0, 55.0])}  # fmt: skip
    a = VehicleEngine(sc, 3, ov).run()
    b = VehicleEngine(sc, 3, ov, loop=True).run()
    one = VehicleEngine(sc, 1, {k: v[2:] for k, v in ov.items()}).run()
    for key in a.trace:
        assert np.array_equal(a.trace[key], b.trace[key]), key
        assert np.array_equal(a.trace[key][:, 2:], one.trace[key]), key
    assert np.array_equal(a.pairs[0].min_clearance_m, b.pairs[0].min_clearance_m)
    assert len(set(np.round(a.pairs[0].d_rel_m[:, 0], 9))) == 3  # the overrides act


@pytest.mark.parametrize("name", ["staging", "fairing", "strapon"])
def test_compiled_force_pass_equals_numpy_reference(name):
    sc = _load(name)
    e = VehicleEngine(sc, 3)
    sim = e._sim()
    e.initial_state(sim.qpos, sim.qvel, e.compiled.model)
    sim.qvel[:] += np.random.default_rng(1).normal(0, 0.3, sim.qvel.shape)
    sim.forward()
    bodies, thr, hin = e._bodies(), e._thrusters(), e._hinges()
    env = e._env()
    pk = e._pack(bodies, thr, hin, env)
    on = np.ones((3, len(hin)), bool)
    x_np, x_nb = np.zeros_like(sim.xfrc_applied), np.zeros_like(sim.xfrc_applied)
    out = forces.loads(
        0.15,
        sc.integration.timestep_s,
        sim.qvel,
        sim.xpos,
        sim.xipos,
        sim.xmat,
        sim.site_xpos,
        bodies,
        thr,
        hin,
        on,
        env,
        x_np,
    )
    mach, q = np.zeros((3, len(bodies))), np.zeros((3, len(bodies)))
    kernel.force_pass(
        0.15, sc.integration.timestep_s, sim.qvel, sim.xpos, sim.xipos, sim.xmat,
        sim.site_xpos, *pk["bodies"],
        *pk["thrusters"], pk["h_int"], pk["h_axis"], pk["h_torque"], on, *pk["env"],
        x_nb, mach, q, np.zeros((3, len(bodies), 2)), proximity.none(3, len(bodies)),
    )  # fmt: skip
    # the same formulas in another order of operations: round-off only
    assert np.max(np.abs(x_np - x_nb)) <= 1e-12 * np.max(np.abs(x_np))
    np.testing.assert_allclose(mach, out["mach"], rtol=1e-12)
    assert np.max(np.abs(x_np)) > 0


HINGE = """
name = "hinge"
description = "a panel on a hinge of a massive base"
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
y_cg_m = 0.0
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
torque_n_m = 10.0
release_time_s = 0.4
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
times_after_release_s = [0.5]
end_after_release_s = 0.5
trace_interval_s = 0.0005
"""

# Against the closed form theta = a t^2 / 2: with the half kick at the start
# (`sepmj.sim.nbody.midstep`) semi-implicit Euler under a constant angular
# acceleration a lands on it exactly at every step. What is
# left is the hinge pins' compliance (soft constraints, time constant 2 ms:
# they stretch by ~ a_c tc^2 ~ 1e-6 m under the panel's centripetal load) and
# the base's recoil (1e6 kg, 1e8 kg m^2: ~1e-7 relative): 1e-4 relative.
# (A base of 1e9 kg stalls MuJoCo's constraint solve: 1e6 is "fixed" enough.)
HINGE_ANGLE_RTOL = 1e-4
# ... plus the pins' settling in the first steps: a constant 7e-8 rad offset.
HINGE_ANGLE_ATOL = 1e-7


def test_hinge_under_constant_torque_is_rotation_about_a_fixed_axis(tmp_path):
    f = tmp_path / "hinge.toml"
    f.write_text(HINGE)
    sc = scenario.load(f)
    res = VehicleEngine(sc, 1).run()
    tr = res.trace
    i_axis = 7.0 + 20.0 * 1.0**2  # about the pivot: Izz + m d^2, d = 1 m (pivot to CG)
    t = tr["t_s"][:, 0]
    rot = Rotation.from_quat(tr["quat_wxyz"][:, 0, 1], scalar_first=True)
    theta = rot.as_rotvec()[:, 2]
    engaged = (t > 0.05) & (t <= 0.4)
    expect = 0.5 * 10.0 / i_axis * t[engaged] ** 2
    np.testing.assert_allclose(theta[engaged], expect, rtol=HINGE_ANGLE_RTOL, atol=HINGE_ANGLE_ATOL)
    # released at 0.4 s: no torque after it, it turns on at its rate
    assert res.release_time_s["hinge"][0] == pytest.approx(0.4, abs=1e-9)
    rate = tr["rates_rad_s"][:, 0, 1, 2]
    late = t > 0.41
    assert np.ptp(rate[late]) < 1e-3 * rate[late].mean()


# Each step's thrust is the table's mean over the step, so the burn's impulse
# is the table's integral exactly; left is round-off and the 1e-6 N/m spring's
# push (measured 2e-11 relative): 1e-9 relative.
THRUSTER_DV_RTOL = 1e-9


def test_thruster_impulse(tmp_path):
    sc_text = SPRING.replace('[[welds]]\nname = "clamp"', '[[welds]]\nname = "clamp"')
    f = tmp_path / "t.toml"
    f.write_text(
        sc_text
        + """
[[thrusters]]
name = "retro"
body = "lower"
site = "lower_base"
direction = [-1.0, 0.0, 0.0]
time_s = [0.0, 0.05, 0.45, 0.5]
thrust_n = [0.0, 1000.0, 1000.0, 0.0]
start_time_s = 0.1
""".replace("release_time_s = 0.0", "release_time_s = 0.0")
    )
    sets = ["springs.s1.stiffness_n_m=1e-6", "analysis.end_after_release_s=0.7",
            "analysis.times_after_release_s=[0.7]", "integration.timestep_s=0.001"]  # fmt: skip
    sc = scenario.load(f, sets)
    res = VehicleEngine(sc, 1).run()
    v = res.trace["vel_m_s"][-1, 0, 0, 0]
    impulse = 1000.0 * (0.45 - 0.05) + 2 * 0.5 * 1000.0 * 0.05  # the table's integral, N s
    assert v == pytest.approx(-impulse / 100.0, rel=THRUSTER_DV_RTOL)


# The exponential law (the paper case's residual thrust): a jump to the level at
# the start and one down at the cutoff; each step's thrust is the law's mean
# over the step (its closed-form integral), so the impulse is exact as the
# table's (measured 3e-11 relative): 1e-9 relative.
EXP_THRUSTER_DV_RTOL = 1e-9


def _retro(tmp_path, law: str):
    """The two-body spring case with a retro-rocket on the lower body, of law (TOML)."""
    f = tmp_path / "t.toml"
    f.write_text(
        SPRING
        + '\n[[thrusters]]\nname = "retro"\nbody = "lower"\nsite = "lower_base"\n'
        + "direction = [-1.0, 0.0, 0.0]\n"
        + law
    )
    return f


def test_exponential_thruster_impulse(tmp_path):
    law = (
        "level_n = 1000.0\ntail_off_start_s = 0.1\ntail_off_time_constant_s = 0.2\n"
        "cutoff_time_s = 0.5\nstart_time_s = 0.1\n"
    )
    f = _retro(tmp_path, law)
    sets = ["springs.s1.stiffness_n_m=1e-6", "analysis.end_after_release_s=0.7",
            "analysis.times_after_release_s=[0.7]", "integration.timestep_s=0.001"]  # fmt: skip
    sc = scenario.load(f, sets)
    assert sc.thrusters[0].exponential
    res = VehicleEngine(sc, 1).run()
    v = res.trace["vel_m_s"][-1, 0, 0, 0]
    # level for 0.1 s, then level * exp(-t' / 0.2) for the 0.4 s to the cutoff
    impulse = 1000.0 * (0.1 + 0.2 * (1.0 - np.exp(-0.4 / 0.2)))  # N s
    assert v == pytest.approx(-impulse / 100.0, rel=EXP_THRUSTER_DV_RTOL)


def test_a_thruster_has_one_law(tmp_path):
    f = _retro(tmp_path, "time_s = [0.0, 0.5]\nthrust_n = [10.0, 10.0]\nlevel_n = 1000.0\n")
    with pytest.raises(ScenarioError) as e:
        scenario.load(f)
    assert e.value.key == "thrusters.retro.level_n" and "one law" in e.value.reason


# Mirror symmetry: the four strap-ons and their mechanisms are each other's
# images under quarter turns about the core's axis; pointed straight up with
# the Earth's rotation and wind off, so is their environment. What breaks it
# is round-off in MuJoCo's coupled constraint solve, and in the half kicks'
# mj_forward at each release (measured 1.8e-9 m at 1.5 s, of 10-20 m): 5e-9 m.
MIRROR_ABS_M = 5e-9


@pytest.mark.slow
def test_strapons_of_a_symmetric_release_fly_mirror_symmetric():
    sets = ["separation.flight_path_angle_deg=90", "environment.earth_rotation=false",
            "analysis.end_after_release_s=1.5", "analysis.times_after_release_s=[1.5]"]  # fmt: skip
    sc = _load("strapon", *sets)
    res = VehicleEngine(sc, 1).run()
    pos = res.trace["pos_m"][:, 0]
    core = pos[:, 0]
    rel = pos[:, 1:] - core[:, None]  # (T, 4, 3), world: x up-ish? the core axis is world z
    axis = Rotation.from_quat(res.trace["quat_wxyz"][0, 0, 0], scalar_first=True).apply([1, 0, 0])
    for k in range(1, 4):
        turn = Rotation.from_rotvec(-axis * (math.pi / 2) * k)
        back = turn.apply(rel[:, k].reshape(-1, 3)).reshape(-1, 3)
        assert np.max(np.abs(back - rel[:, 0])) <= MIRROR_ABS_M, k
    assert np.max(np.linalg.norm(rel[-1, 0] - rel[0, 0])) > 5.0  # they did separate
