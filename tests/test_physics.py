"""Physics against closed forms, each with a named tolerance and its reason."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from sepmj.physics import earth, gravity
from sepmj.physics.forces import Loads
from sepmj.sim import engine
from sepmj.sim.model import build
from tests.conftest import VACUUM, variant

# Semi-implicit Euler, read as leapfrog (forces at qvel + a dt/2), is exact for
# the piecewise spring force but for the step in which the dead band is
# entered; the end-of-stroke velocity error is 0.006% at 2 ms (measured).
SPRING_VELOCITY_REL_TOL = 5e-3  # the acceptance: 0.5%
STROKE_TIME_ABS_TOL_S = 1e-3  # the acceptance: 1 ms (crossing interpolated)
MOMENTUM_REL_TOL = 1e-9  # internal forces cancel to round-off: 400 steps of ~1e-16
# Plain symplectic Euler's position error for a decelerating body is a*t*dt/2,
# a ~ 60 m/s^2, t = 1 s, dt = 2 ms: 0.06 m on ~450 m, 1.3e-4 relative; the
# leapfrog force timing makes it second order, so this first-order bound is safe.
DRAG_POSITION_REL_TOL = 2e-4
DRAG_VELOCITY_REL_TOL = 1e-4  # velocity error a*dt*(dv/v) ~ 1e-5
# Coriolis: the second-order expansion x0 + v t + a t^2/2 omits O(W^2 v t^3)
# ~ 1e-5 m; first-order Euler would add a*t*dt/2 ~ 1e-4 m. Deflection is ~0.1 m.
CORIOLIS_ABS_TOL_M = 5e-4
APPLYFT_REL_TOL = 1e-10  # the same arithmetic, two codes: round-off only


def _mu(m1, m2):
    return m1 * m2 / (m1 + m2)


def stack_cg(tr, sc):
    """CG position and velocity of the clamped stack, (T, 3) each.

    The spring preload flexes the (soft) clamp weld by ~1 mm at the start, which
    moves each body relative to the CG but not the CG itself.
    """
    mb, mp, mc = sc.booster.mass_kg, sc.payload.mass_kg, sc.parachute.mass_kg
    cg = (mb * tr["booster_pos"][:, 0] + mp * tr["payload_pos"][:, 0]) / (mb + mp)
    vp = ((mp - mc) * tr["payload_vel"][:, 0] + mc * tr["chute_vel"][:, 0]) / mp
    return cg, (mb * tr["booster_vel"][:, 0] + mp * vp) / (mb + mp)


@pytest.fixture(scope="module")
def vacuum_run():
    sc = variant(
        *VACUUM,
        "analysis.trace_interval_s=0.001",
        "analysis.end_after_release_s=0.8",
        "analysis.times_after_release_s=[0.5, 0.8]",
    )
    eng = engine.Engine(sc, 1)
    return sc, eng, eng.run(trace=True)


def test_vacuum_spring_separation_velocity_and_stroke(vacuum_run):
    sc, _eng, res = vacuum_run
    tr = res.trace.arrays()
    k, x0 = sc.spring.stiffness_n_m, sc.spring.compression_m
    mu = _mu(sc.booster.mass_kg, sc.payload.mass_kg)
    omega = math.sqrt(k / mu)
    v_expect = x0 * omega
    assert abs(v_expect - 1.770) < 5e-4  # the figure for the paper's masses
    i = np.searchsorted(tr["t_s"], 0.5)  # before bag ejection at +0.6 s
    m_c = sc.parachute.mass_kg
    m_s = sc.payload.mass_kg - m_c
    v_pay = (m_s * tr["payload_vel"][i, 0] + m_c * tr["chute_vel"][i, 0]) / sc.payload.mass_kg
    v_rel = np.linalg.norm(v_pay - tr["booster_vel"][i, 0])
    assert v_rel == pytest.approx(v_expect, rel=SPRING_VELOCITY_REL_TOL)
    t_stroke = (math.pi / 2) / omega
    assert abs(res.stroke_end_s[0] - t_stroke) < STROKE_TIME_ABS_TOL_S


def test_vacuum_momentum_conserved_through_release_and_ejection(vacuum_run):
    sc, eng, _res = vacuum_run
    tr = _res.trace.arrays()
    m_b, m_c = sc.booster.mass_kg, sc.parachute.mass_kg
    m_s = sc.payload.mass_kg - m_c
    p = m_b * tr["booster_vel"][:, 0] + m_s * tr["payload_vel"][:, 0] + m_c * tr["chute_vel"][:, 0]
    p0 = np.linalg.norm(p[0])
    assert tr["ejected"][-1, 0]  # the mortar fired within the window
    assert np.max(np.linalg.norm(p - p[0], axis=1)) / p0 < MOMENTUM_REL_TOL


def test_drag_deceleration_at_constant_density():
    """The clamped stack alone, constant density, constant C_A: v = v0/(1 + k v0 t)."""
    rho, ca_b, ca_p = 1.2, 1.0, 0.8
    sc = variant(
        "environment.gravity=false",
        "environment.earth_rotation=false",
        "environment.wind=false",
        "thrust.level_n=0.0",
        'environment.atmosphere_model="constant"',
        f"environment.constant_density_kg_m3={rho}",
        "clamp.release_time_s=1.0",
        "clamp.booster_ca_factor_clamped=1.0",
        "analysis.end_after_release_s=0.5",
        "analysis.times_after_release_s=[0.5]",
        "analysis.trace_interval_s=0.01",
    )
    # flat tables: C_A independent of Mach and incidence
    import dataclasses

    from sepmj.core import scenario as S

    a = sc.aero
    flat = lambda tab, c: tuple(tuple(c for _ in r) for r in tab)  # noqa: E731
    sc = S.replace_path(
        sc,
        "aero",
        dataclasses.replace(
            a,
            booster=dataclasses.replace(a.booster, ca=flat(a.booster.ca, ca_b)),
            payload=dataclasses.replace(a.payload, ca=flat(a.payload.ca, ca_p)),
        ),
    )
    res = engine.Engine(sc, 1).run(trace=True)
    tr = res.trace.arrays()
    m = sc.booster.mass_kg + sc.payload.mass_kg
    s_ref = sc.aero.booster.ref_area_m2
    cas = ca_b * sc.aero.booster.ca_scale + ca_p * sc.aero.payload.ca_scale
    k = rho * s_ref * cas / (2 * m)
    sound = math.sqrt(1.4 * 287.05287 * sc.environment.constant_temperature_k)
    v0 = sc.separation.mach * sound
    t = tr["t_s"] + 1.0  # time since start (release at 1 s)
    sel = t <= 1.0
    cg, vcg = stack_cg(tr, sc)
    dist = np.linalg.norm(cg[sel] - cg[0], axis=1)
    vel = np.linalg.norm(vcg[sel], axis=1)
    tt = t[sel]
    assert vel == pytest.approx(v0 / (1 + k * v0 * tt), rel=DRAG_VELOCITY_REL_TOL)
    expect = np.log1p(k * v0 * tt) / k
    assert dist[-1] == pytest.approx(expect[-1], rel=DRAG_POSITION_REL_TOL)
    assert vel[-1] < 0.9 * v0  # the check is not vacuous: the stack slowed by > 10%


def test_coriolis_deflection_of_a_free_body():
    lat = 35.0
    sc = variant(
        "environment.atmosphere=false",
        "environment.gravity=false",
        "environment.wind=false",
        "thrust.level_n=0.0",
        f"environment.latitude_deg={lat}",
        "environment.azimuth_deg=0.0",
        "separation.flight_path_angle_deg=0.0",
        "separation.heading_deg=0.0",
        "clamp.release_time_s=2.0",
        "analysis.end_after_release_s=0.1",
        "analysis.times_after_release_s=[0.1]",
    )
    res = engine.Engine(sc, 1).run(trace=True)
    tr = res.trace.arrays()
    t = tr["t_s"] + 2.0
    i = np.searchsorted(t, 2.0 - 1e-9)
    cg, vcg = stack_cg(tr, sc)
    p0, v0 = cg[0], vcg[0]
    w = earth.earth_rate(lat, 0.0)
    a0 = earth.apparent_accel(p0, v0, w)
    expect = p0 + v0 * t[i] + 0.5 * a0 * t[i] ** 2
    got = cg[i]
    deflection = np.linalg.norm(0.5 * a0 * t[i] ** 2)
    assert deflection > 0.05  # y deflection 2 W v sin(lat) t^2 / 2 ~ 0.08 m, plus centrifugal
    assert np.linalg.norm(got - expect) < CORIOLIS_ABS_TOL_M
    # the cross-range part is the Coriolis one: -2 (w x v)_y t^2 / 2
    y_expect = -np.cross(w, v0)[1] * t[i] ** 2
    assert got[1] - p0[1] == pytest.approx(y_expect, abs=CORIOLIS_ABS_TOL_M)


def test_gravity_law():
    g0 = gravity.gravity_accel(np.zeros(3))
    assert g0 == pytest.approx([0, 0, -9.80665], rel=1e-12)
    g10 = np.linalg.norm(gravity.gravity_accel(np.array([0, 0, 10000.0])))
    r0 = gravity.R_EARTH_M
    assert g10 == pytest.approx(9.80665 * (r0 / (r0 + 1e4)) ** 2, rel=1e-12)


def test_off_cg_force_matches_mj_applyft(paper):
    v = build(paper)
    m = v.model
    d = mujoco.MjData(m)
    rng = np.random.default_rng(7)
    d.qpos[3:7] = [0.9, 0.1, -0.3, 0.2]
    d.qpos[3:7] /= np.linalg.norm(d.qpos[3:7])
    mujoco.mj_forward(m, d)
    for body in ("booster", "payload"):
        bid = v.body[body]
        f = rng.normal(size=3) * 1e3
        tq = rng.normal(size=3) * 1e2
        pt = d.xipos[bid] + rng.normal(size=3)
        loads = Loads(1, m.nbody)
        loads.add(bid, f[None], pt[None], d.xipos[bid][None], tq[None])
        # ours: through xfrc_applied; reference: mj_applyFT into qfrc_applied
        d.xfrc_applied[:] = loads.xfrc[0]
        d.qfrc_applied[:] = 0
        mujoco.mj_forward(m, d)
        ours = d.qfrc_smooth.copy()
        ref = np.zeros(m.nv)
        mujoco.mj_applyFT(m, d, f, tq, pt, bid, ref)
        d.xfrc_applied[:] = 0
        d.qfrc_applied[:] = ref
        mujoco.mj_forward(m, d)
        assert ours == pytest.approx(d.qfrc_smooth, rel=APPLYFT_REL_TOL, abs=1e-9)
        assert np.linalg.norm(ref) > 0


STOWED_POS_ABS_TOL_M = 1e-9  # closed-form placement against the kinematics: round-off


def test_stowed_parachute_rides_at_its_stowage_point(vacuum_run):
    """No constraint holds it: the engine carries its mass in the payload body and
    sets its slides to the stowage point before each step's kinematics."""
    sc, eng, res = vacuum_run
    tr = res.trace.arrays()
    stowed = ~tr["ejected"][:, 0]
    assert stowed.sum() > 40 and (~stowed).sum() > 40  # 4 ms steps, 0.8 s
    q = tr["payload_quat"][stowed, 0]
    from scipy.spatial.transform import Rotation

    rot = Rotation.from_quat(q, scalar_first=True)
    want = tr["payload_pos"][stowed, 0] + rot.apply([eng.vehicle.stowage_x_m, 0.0, 0.0])
    assert np.max(np.abs(tr["chute_pos"][stowed, 0] - want)) < STOWED_POS_ABS_TOL_M
    assert eng.vehicle.model.neq == 1  # the clamp weld only
