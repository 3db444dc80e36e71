"""The engine's fused force pass against its parts, and the wind profile.

`sepmj.sim.stepforces` evaluates every load of every world in one compiled loop.
Here the same loads are assembled the long way, from each force module's public
batched function and the `forces.Loads` adapter (itself checked against
`mj_applyFT` in test_physics.py), on states that exercise every branch: clamped
and released, stowed, bag, reefed and full canopy, slack and taut riser, wind
and Earth rotation on, tumbling bodies; with the wake off and on.

Tolerance FUSED_REL_TOL = 1e-12 relative to each load's scale: the two paths
evaluate the same formulas through the same scalar kernels, but sum the loads
of one body in a different order, which changes the last bits only.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from sepmj.physics import aero, atmosphere, earth, gravity, parachute, thrust, vec, wake, wind
from sepmj.physics.forces import Loads
from sepmj.sim import engine, kinematics, stepforces
from sepmj.sim.sims import BatchSim
from tests.conftest import variant

FUSED_REL_TOL = 1e-12
N = 8

WINDY = [
    "environment.wind_profile.altitude_m=[0.0, 5000.0, 12000.0]",
    "environment.wind_profile.speed_m_s=[5.0, 40.0, 25.0]",
    "environment.wind_profile.direction_from_deg=[270.0, 300.0, 200.0]",
]
WAKE_ON = ["aero.wake.enabled=true"]


def _state(sc, ejected=None):
    """An engine, its batch and a perturbed, tumbling state of N worlds.

    Worlds not `ejected` carry the parachute at its stowage point and its mass
    in the payload body, as the engine does; ejected ones have the split payload.
    """
    rng = np.random.default_rng(7)
    ov = {
        "payload.mass_kg": sc.payload.mass_kg * rng.uniform(0.9, 1.1, N),
        "parachute.riser_stiffness_n_m": sc.parachute.riser_stiffness_n_m
        * rng.uniform(0.8, 1.2, N),
        "aero.booster.ca_scale": rng.uniform(0.85, 1.15, N),
        "parachute.cd_s_scale": rng.uniform(0.7, 1.3, N),
    }
    eng = engine.Engine(sc, N, ov, nthread=1)
    sim = BatchSim(eng.vehicle.model, N, 1)
    mv = eng.apply_model_values(sim)
    eng.stow(sim, mv)
    eng.initial_state(sim.qpos, sim.qvel)
    v = eng.vehicle
    qpos = np.array(sim.qpos)
    for name in ("booster", "payload"):
        a = v.qpos_adr[name]
        q = Rotation.from_quat(qpos[:, a + 3 : a + 7], scalar_first=True)
        tilt = Rotation.from_rotvec(rng.normal(0.0, 0.3, (N, 3)))
        qpos[:, a + 3 : a + 7] = (tilt * q).as_quat(scalar_first=True)
    # the parachute anywhere from stowed to well past line stretch, behind the payload
    a = v.qpos_adr["chute"]
    qpos[:, a : a + 3] += rng.normal(0.0, 1.0, (N, 3)) + np.linspace(0.0, -30.0, N)[:, None]
    qvel = np.array(sim.qvel) + rng.normal(0.0, 5.0, sim.qvel.shape)
    for name in ("booster", "payload"):
        d = v.qvel_adr[name]
        qvel[:, d + 3 : d + 6] = rng.normal(0.0, 2.0, (N, 3))
    ejected = np.ones(N, bool) if ejected is None else ejected
    kinematics.place_at_site(
        eng._layout, qpos, ~ejected, v.body["chute"], v.site["payload_chute_stowage"]
    )
    body_ipos = np.array(np.broadcast_to(sim.field_values("body_ipos"), (N, v.model.nbody, 3)))
    inertia = np.stack([mv[f"payload.{a}_kg_m2"] for a in ("ixx", "iyy", "izz")], axis=1)
    for i in np.nonzero(ejected)[0]:
        split = eng._split(i, mv["payload.mass_kg"], inertia, mv["parachute.mass_kg"])
        body_ipos[i, v.body["payload"]] = (split.struct_com_x_m, 0.0, 0.0)
    kin = kinematics.kinematics(eng._layout, qpos, body_ipos)
    return eng, mv, kin, qvel


def _by_parts(eng, mv, kin, qv, t, released, ejected, t_ls):
    """The loads assembled from the public batched functions and `Loads`."""
    sc, p, v = eng.scenario, eng.p, eng.vehicle
    env = sc.environment
    ib, ip, ic = (v.body[k] for k in ("booster", "payload", "chute"))
    qb, qp, qc = (v.qvel_adr[k] for k in ("booster", "payload", "chute"))
    site = kin.site_xpos
    rot_b = kin.xmat[:, ib].reshape(N, 3, 3)
    rot_p = kin.xmat[:, ip].reshape(N, 3, 3)
    om_b, om_p = qv[:, qb + 3 : qb + 6], qv[:, qp + 3 : qp + 6]
    com_b, com_p, com_c = kin.xipos[:, ib], kin.xipos[:, ip], kin.xipos[:, ic]
    m_c = mv["parachute.mass_kg"]
    m_s = mv["payload.mass_kg"] - m_c
    # stowed: the payload body is the stage; structure and parachute mass points
    stowed = ~ejected[:, None]
    origin_p, stow = kin.xpos[:, ip], site[:, v.site["payload_chute_stowage"]]
    pt_p = np.where(stowed, origin_p - (m_c / m_s)[:, None] * (stow - origin_p), com_p)
    pt_c = np.where(stowed, stow, com_c)
    om_p_w = vec.matvec(rot_p, om_p)
    vel_b = qv[:, qb : qb + 3] + vec.cross(vec.matvec(rot_b, om_b), com_b - kin.xpos[:, ib])
    vel_p = qv[:, qp : qp + 3] + vec.cross(om_p_w, pt_p - origin_p)
    vel_c = np.where(
        stowed, qv[:, qp : qp + 3] + vec.cross(om_p_w, stow - origin_p), qv[:, qc : qc + 3]
    )
    coms = np.concatenate([com_b, pt_p, pt_c])
    vels = np.concatenate([vel_b, vel_p, vel_c])
    rc = coms.copy()
    rc[:, 2] += gravity.R_EARTH_M
    alt = vec.norm(rc) - gravity.R_EARTH_M
    atm = atmosphere.us76(alt)
    w = eng.wind_tab
    vair = vels - wind.wind_velocity(alt, *w, env.azimuth_deg)
    masses = np.concatenate([mv["booster.mass_kg"], m_s, m_c])
    acc = gravity.gravity_accel(coms) + earth.apparent_accel(
        coms, vels, earth.earth_rate(env.latitude_deg, env.azimuth_deg)
    )
    f_body = masses[:, None] * acc
    ca_b = p.aero.booster.ca_scale * np.where(released, 1.0, p.clamp.booster_ca_factor_clamped)
    rho, snd = atm.density_kg_m3, atm.speed_of_sound_m_s
    ab = aero.aero_loads(
        eng.aero_b, rot_b, vair[:N], om_b, rho[:N], snd[:N],
        p.aero.booster.ref_area_m2, p.aero.booster.ref_length_m, ca_b,
    )  # fmt: skip
    ap = aero.aero_loads(
        eng.aero_p, rot_p, vair[N : 2 * N], om_p, rho[N : 2 * N], snd[N : 2 * N],
        p.aero.payload.ref_area_m2, p.aero.payload.ref_length_m, p.aero.payload.ca_scale,
    )  # fmt: skip
    th = thrust.residual_thrust(
        t, p.thrust.level_n, p.thrust.tail_off_start_s, p.thrust.tail_off_time_constant_s,
        p.thrust.cutoff_time_s,
    )  # fmt: skip
    t_disreef = p.clamp.release_time_s + (
        p.parachute.full_start_launch_s - p.parachute.launch_clock_at_release_s
    )
    pc = p.parachute
    cds, phase = parachute.drag_area(
        t, ejected, t_ls, t_disreef, pc.bag_cd_s_m2, pc.reefed_cd_s_m2, pc.full_cd_s_m2,
        pc.reefed_fill_time_s, pc.full_fill_time_s, pc.fill_exponent, pc.cd_s_scale,
    )  # fmt: skip
    vc = vair[2 * N :]
    sp = vec.norm(vc)
    # the wakes, from the public functions: booster behind payload (released),
    # behind the canopy (after line stretch), parachute behind payload (ejected)
    wk = sc.aero.wake
    attach = site[:, v.site["payload_riser_attach"]]
    nose_b = site[:, v.site["booster_aero_ref"]]
    vp = vair[N : 2 * N]
    d_p = np.sqrt(4.0 * p.aero.payload.ref_area_m2 / np.pi)
    wargs = dict(
        beta=p.aero.wake.beta, virtual_origin_diameters=p.aero.wake.virtual_origin_diameters,
        min_q_ratio=p.aero.wake.min_q_ratio, mach_grid=wk.mach, spread_factor=wk.spread_factor,
    )  # fmt: skip
    r_bp = wake.q_ratio(*wake.offsets(nose_b, attach, vp, d_p), ap.ca, ap.mach, **wargs)
    r_bc = wake.q_ratio(
        *wake.offsets(nose_b, pt_c, vc, wake.canopy_diameter_m(cds)), wake.CANOPY_CD0,
        sp / snd[2 * N :], **wargs,
    )  # fmt: skip
    r_cp = wake.q_ratio(*wake.offsets(pt_c, attach, vp, d_p), ap.ca, ap.mach, **wargs)
    on = wk.enabled
    rw_b = np.where(on & wk.booster_behind_payload & released, r_bp, 1.0) * np.where(
        on & wk.booster_behind_chute & (t >= t_ls) & (cds > 0), r_bc, 1.0
    )
    rw_c = np.where(on & wk.chute_behind_payload & ejected, r_cp, 1.0)
    f_chute = -(0.5 * rho[2 * N :] * sp**2 * cds / sp * rw_c)[:, None] * vc
    k_r, L_r = mv["parachute.riser_stiffness_n_m"], mv["parachute.riser_length_m"]
    c_r = 2.0 * pc.riser_damping_ratio * np.sqrt(k_r * m_c)
    length = kin.ten_length[:, v.tendon["riser"]]
    u = site[:, v.site["chute_apex"]] - attach
    u /= vec.norm(u)[:, None]
    rate = vec.dot(u, vel_c - (vel_p + vec.cross(om_p_w, attach - pt_p)))
    f_d = np.where(length > L_r, np.maximum(c_r * rate, -k_r * (length - L_r)), 0.0)
    loads = Loads(N, v.model.nbody)
    loads.add_at_com(ib, f_body[:N])
    loads.add(ip, f_body[N : 2 * N], pt_p, com_p)
    f_c = f_body[2 * N :]
    loads.add(ip, np.where(stowed, f_c, 0.0), pt_c, com_p)  # the stowed chute rides along
    loads.add_at_com(ic, np.where(stowed, 0.0, f_c))
    loads.add(ib, rw_b[:, None] * ab.force_n, nose_b, com_b, rw_b[:, None] * ab.moment_nm)
    loads.add(ip, ap.force_n, site[:, v.site["payload_aero_ref"]], com_p, ap.moment_nm)
    loads.add(ib, th[:, None] * rot_b[:, :, 0], site[:, v.site["booster_nozzle"]], com_b)
    loads.add_at_com(ic, f_chute - f_d[:, None] * u)
    loads.add(ip, f_d[:, None] * u, attach, com_p)
    return loads.xfrc, dict(
        mach_booster=ab.mach, mach_payload=ap.mach, axial_payload_n=ap.axial_n,
        thrust_n=th, chute_cd_s_m2=cds, phase=phase, riser_damping_force_n=f_d,
        chute_drag_n=vec.norm(f_chute), axial_booster_n=ab.axial_n * rw_b,
        wake_q_ratio_booster=rw_b, wake_q_ratio_chute=rw_c,
    )  # fmt: skip


@pytest.mark.parametrize("wake_on", [False, True], ids=["wake-off", "wake-on"])
@pytest.mark.parametrize("t_s", [0.05, 0.9, 1.6, 2.6])
def test_fused_pass_equals_its_parts(t_s: float, wake_on: bool) -> None:
    sc = variant(*WINDY, *(WAKE_ON if wake_on else ()))
    released = np.arange(N) % 4 != 0
    ejected = np.arange(N) % 3 != 0
    eng, mv, kin, qvel = _state(sc, ejected)
    # line stretch: never, just now, long ago (reefed, then past disreef)
    t_ls = np.where(np.arange(N) % 2 == 0, np.inf, t_s - np.linspace(0.0, 1.5, N))
    xfrc, diag = _pass(eng, mv, kin, qvel, released, ejected, t_ls, t_s)
    want, cols = _by_parts(eng, mv, kin, qvel, t_s, released, ejected, t_ls)
    scale = np.abs(want).max(axis=0, keepdims=True) + 1e-300
    np.testing.assert_array_less(np.abs(xfrc - want) / scale, FUSED_REL_TOL)
    for name, value in cols.items():
        np.testing.assert_allclose(
            diag[:, stepforces.OUT[name]], value, rtol=FUSED_REL_TOL, atol=0, err_msg=name
        )
    phases = set(cols["phase"].tolist())
    if t_s > 1.0:  # the states really cover the branches
        assert {parachute.STOWED, parachute.BAG} <= phases and len(phases) >= 3
    ratios = np.concatenate([cols["wake_q_ratio_booster"], cols["wake_q_ratio_chute"]])
    if wake_on:  # some world really is in a wake, some is not
        assert ratios.min() < 0.99 and ratios.max() == 1.0
    else:
        assert np.all(ratios == 1.0)


def test_environment_switches_zero_their_loads() -> None:
    """Vacuum, no gravity, no rotation, no thrust: nothing but the riser acts."""
    sc = variant("environment.atmosphere=false", "environment.gravity=false",
                 "environment.earth_rotation=false", "thrust.level_n=0.0")  # fmt: skip
    eng, mv, kin, qvel = _state(sc)
    prm, idx = eng.force_inputs(mv)
    xfrc = np.zeros((N, eng.vehicle.model.nbody, 6))
    diag = np.zeros((N, len(stepforces.OUT_COLUMNS)))
    ones = np.ones(N, bool)
    stepforces.loads(
        1.0, qvel, kin, ones, ones, np.zeros(N), prm, idx, eng.environment,
        eng.aero_b, eng.aero_p, xfrc, diag,
    )  # fmt: skip
    ib = eng.vehicle.body["booster"]
    assert np.all(xfrc[:, ib] == 0.0)
    assert np.all(diag[:, stepforces.OUT["chute_drag_n"]] == 0.0)


def test_pack_params_names_its_columns() -> None:
    with pytest.raises(ValueError, match="missing"):
        stepforces.pack_params({"mass_booster_kg": 1.0}, 2)


def test_wind_profile_interpolates_components() -> None:
    """Against np.interp of the components, and held outside the table."""
    alt_tab = np.array([0.0, 5000.0, 12000.0])
    speed = np.array([5.0, 40.0, 25.0])
    frm = np.array([270.0, 300.0, 200.0])
    az = 30.0
    alt = np.array([-100.0, 0.0, 2500.0, 5000.0, 9000.0, 12000.0, 20000.0])
    got = wind.wind_velocity(alt, alt_tab, speed, frm, az)
    ang = np.radians(az) - np.radians(frm + 180.0)
    want_x = np.interp(alt, alt_tab, speed * np.cos(ang))
    want_y = np.interp(alt, alt_tab, speed * np.sin(ang))
    np.testing.assert_allclose(got[:, 0], want_x, rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(got[:, 1], want_y, rtol=1e-14, atol=1e-14)
    assert np.all(got[:, 2] == 0.0)
    # x north, so y points west: a wind from the west (270) blows along -y
    w = wind.wind_velocity(np.array([0.0]), alt_tab, speed, frm, 0.0)[0]
    np.testing.assert_allclose(w, [0.0, -5.0, 0.0], atol=1e-12)


# The wake at a set place: the booster moved, as a rigid body, to a point given
# relative to the payload's base and its wake axis.
CALM = ["environment.wind=false"]


def _booster_moved(eng, kin, delta):
    """kin with the booster body translated by delta (N, 3), m, in place."""
    v = eng.vehicle
    ib = v.body["booster"]
    own = np.nonzero(v.model.site_bodyid == ib)[0]
    kin.xpos[:, ib] += delta
    kin.xipos[:, ib] += delta
    kin.site_xpos[:, own] += delta[:, None, :]
    return kin


def _pass(eng, mv, kin, qvel, released, ejected, t_ls, t_s=0.4):
    prm, idx = eng.force_inputs(mv)
    xfrc = np.zeros((N, eng.vehicle.model.nbody, 6))
    diag = np.zeros((N, len(stepforces.OUT_COLUMNS)))
    stepforces.loads(
        t_s, qvel, kin, released, ejected, t_ls, prm, idx, eng.environment,
        eng.aero_b, eng.aero_p, xfrc, diag,
    )  # fmt: skip
    return xfrc, diag


def _booster_in_wake_frame(t_ls, place):
    """The force pass with the wake off and on, the booster moved to where
    place(base, e, normal) (each (N, 3)) puts its nose; {on: (sc, eng, xfrc, diag)}."""
    ones = np.ones(N, bool)
    got = {}
    for on in (False, True):
        sc = variant(*CALM, *(WAKE_ON if on else ()))
        eng, mv, kin, qvel = _state(sc)
        _, diag = _pass(eng, mv, kin, qvel, ones, ones, t_ls)
        base, e, nrm = _axis_frame(eng, kin, diag)
        nose = kin.site_xpos[:, eng.vehicle.site["booster_aero_ref"]]
        kin = _booster_moved(eng, kin, place(base, e, nrm) - nose)
        got[on] = (sc, eng, *_pass(eng, mv, kin, qvel, ones, ones, t_ls))
    return got


def _axis_frame(eng, kin, diag):
    """Payload base (N, 3), wake-axis unit vector (N, 3) and a unit normal to it."""
    v = eng.vehicle
    base = kin.site_xpos[:, v.site["payload_riser_attach"]]
    vp = diag[:, [stepforces.OUT[f"vel_payload_{c}"] for c in "xyz"]]  # calm: v_air = v
    e = -vp / np.linalg.norm(vp, axis=1, keepdims=True)
    n = np.cross(e, [0.0, 0.0, 1.0])
    return base, e, n / np.linalg.norm(n, axis=1, keepdims=True)


def test_booster_outside_the_wake_feels_the_free_stream() -> None:
    """Far downstream and off axis, or ahead of the payload: the booster's loads
    with the wake on equal those with it off (to 1e-12; the ratio is exactly 1)."""
    t_ls = np.full(N, 0.1)  # the canopy's wake on too
    # 50 m to 2 km downstream, 100 m to the side; the last two ahead of the payload
    down = np.concatenate([np.geomspace(50.0, 2000.0, N - 2), [-5.0, -50.0]])
    side = np.concatenate([np.full(N - 2, 100.0), [0.0, 0.0]])
    got = _booster_in_wake_frame(
        t_ls, lambda base, e, nrm: base + down[:, None] * e + side[:, None] * nrm
    )
    (_, _, x_off, _), (_, eng, x_on, d_on) = got[False], got[True]
    ib = eng.vehicle.body["booster"]
    scale = np.abs(x_off[:, ib]).max() + 1e-300
    np.testing.assert_array_less(np.abs(x_on[:, ib] - x_off[:, ib]) / scale, 1e-12)
    assert np.all(d_on[:, stepforces.OUT["wake_q_ratio_booster"]] == 1.0)


def test_booster_on_the_axis_drags_the_closed_form_ratio_of_its_free_stream_drag() -> None:
    """On the payload's wake axis at set distances behind its base, the booster's
    drag is (1 - u1/U)^2 of its free-stream drag, u1/U from Schlichting's closed
    form written out here (not the kernel), to FUSED_REL_TOL."""
    never = np.full(N, np.inf)  # no canopy wake: the payload's alone
    dist_m = np.array([0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 40.0, 80.0])
    res = _booster_in_wake_frame(never, lambda base, e, _: base + dist_m[:, None] * e)
    (_, _, x_off, d_off), (sc, eng, x_on, d_on) = res[False], res[True]
    wk, S = sc.aero.wake, sc.aero.payload.ref_area_m2
    col = stepforces.OUT
    cd = d_on[:, col["axial_payload_n"]] / (d_on[:, col["q_payload_pa"]] * S)
    D = np.sqrt(4.0 * S / np.pi)
    xe = dist_m / D + wk.virtual_origin_diameters
    b = (105.0 * wk.beta**2 / (2.0 * np.pi)) ** (1 / 3) * (np.pi / 4.0 * cd * xe) ** (1 / 3)
    u1 = 35.0 * cd / (72.0 * b**2)  # centreline, diameters: (35/18pi) C_D A / b^2
    ratio = np.maximum((1.0 - np.minimum(u1, 1.0)) ** 2, wk.min_q_ratio)
    assert ratio.min() < 0.5 and ratio.max() < 1.0  # really in the wake
    np.testing.assert_allclose(
        d_on[:, col["axial_booster_n"]], ratio * d_off[:, col["axial_booster_n"]],
        rtol=FUSED_REL_TOL, atol=0,
    )  # fmt: skip
    ib = eng.vehicle.body["booster"]
    # the ratio reported is the one applied, and it moves the booster's loads
    np.testing.assert_allclose(
        d_on[:, col["wake_q_ratio_booster"]], ratio, rtol=FUSED_REL_TOL, atol=0
    )
    assert np.all(x_on[:, ib, :3] != x_off[:, ib, :3])
