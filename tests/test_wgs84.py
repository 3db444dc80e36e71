"""sepmj.physics.wgs84: the WGS-84 Earth, J2 gravity, frames and NESC's outputs.

Two kinds of check:

* unit checks of each function against closed forms, finite differences and the
  NASA data's own t = 0 values;
* a reference flight: a 6-DOF integration in ECI (scipy's DOP853 at rtol 1e-12,
  independent of MuJoCo) of every NESC case here, with this module's gravity, initial
  state and output conversion, must meet issue #19's tolerances against the NASA
  median (tools/nesc_data.py). It proves the physics the engine will plug into; the
  same check with J2 left out, or with drag on the inertial instead of the
  air-relative velocity, fails.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from sepmj.physics import wgs84
from sepmj.physics.atmosphere import us76
from tests.conftest import load_tool

nd = load_tool("nesc_data")
FT = nd.FT_M

# Tolerances of the unit checks, each with its reason.
ROUND_TRIP_M = 1e-6  # the brief's bound for the geodetic round trip, -1 km .. 100 km
FD_REL = 1e-6  # central differences of smooth maps at steps ~1e-3 of their scale
DATA_T0_REL = 1e-9  # the NASA files print 12+ digits; sims 03-06 agree to 1e-11 at t = 0
ANGLE_DEG = 1e-9  # double-precision trigonometry on angles of order 100 deg

needs_data = pytest.mark.skipif(not nd.DATA_DIR.is_dir(), reason="no ../shared/nesc data")


def _grid(n=7):
    lat = np.array([-90.0, -89.9999, -45.0, -0.001, 0.0, 30.0, 67.5, 89.9999, 90.0])
    lon = np.linspace(-180.0, 180.0, n)
    alt = np.array([-1000.0, 0.0, 9144.0, 30000.0, 100000.0])
    return np.meshgrid(lat, lon, alt, indexing="ij")


def test_derived_constants_are_wgs84s():
    assert wgs84.B_M == pytest.approx(6356752.314245, abs=1e-6)  # NIMA TR8350.2 table 3.1
    assert wgs84.E2 == pytest.approx(6.69437999014e-3, rel=1e-11)
    # NESC's ft value is WGS-84's GM to the 7 digits it prints
    assert 1.4076443e16 * FT**3 == pytest.approx(wgs84.GM_M3_S2, rel=1e-6)


def test_geodetic_round_trip():
    lat, lon, alt = _grid()
    r = wgs84.geodetic_to_ecef(lat, lon, alt)
    assert r.shape == lat.shape + (3,)
    lat2, lon2, alt2 = wgs84.ecef_to_geodetic(r)
    assert np.abs(alt2 - alt).max() < ROUND_TRIP_M
    # latitude as a distance along the meridian, longitude away from the poles
    assert (np.abs(np.radians(lat2 - lat)) * 6.4e6).max() < ROUND_TRIP_M
    off_pole = np.abs(lat) < 89.0
    dlon = nd.wrap_deg(lon2 - lon)[off_pole]
    assert (np.abs(np.radians(dlon)) * 6.4e6).max() < ROUND_TRIP_M
    back = wgs84.geodetic_to_ecef(lat2, lon2, alt2)
    assert np.abs(back - r).max() < ROUND_TRIP_M


def test_geodetic_to_ecef_known_points():
    # NASA's ECEF x of case 1's start (sim 05 prints it to 17 digits)
    x = wgs84.geodetic_to_ecef(0.0, 0.0, 30000 * FT)
    assert x[0] == pytest.approx(2.0955646325459316e7 * FT, abs=1e-6)
    assert np.abs(x[1:]).max() == 0.0
    pole = wgs84.geodetic_to_ecef(90.0, 0.0, 100.0)
    assert pole[2] == pytest.approx(wgs84.B_M + 100.0, abs=1e-6)


def test_ned_axes_are_the_geodetic_derivatives():
    """N, E, D are the unit derivatives of the ECEF position in latitude, longitude
    and -altitude, and the radii of curvature are their lengths."""
    lat, lon, h = 37.0, -122.0, 2500.0
    c = wgs84.c_ecef_ned(lat, lon)
    assert c @ c.T == pytest.approx(np.eye(3), abs=1e-15)
    assert np.linalg.det(c) == pytest.approx(1.0, abs=1e-15)
    m, n = wgs84.radii_of_curvature(lat)
    d = 1e-3  # deg and m
    g = wgs84.geodetic_to_ecef
    dn = (g(lat + d, lon, h) - g(lat - d, lon, h)) / (2 * np.radians(d))
    de = (g(lat, lon + d, h) - g(lat, lon - d, h)) / (2 * np.radians(d))
    du = (g(lat, lon, h + d) - g(lat, lon, h - d)) / (2 * d)
    assert dn == pytest.approx(c[:, 0] * (m + h), rel=FD_REL)
    assert de == pytest.approx(c[:, 1] * (n + h) * np.cos(np.radians(lat)), rel=FD_REL)
    assert du == pytest.approx(-c[:, 2], abs=FD_REL)
    eq = wgs84.c_ecef_ned(0.0, 0.0)
    assert eq == pytest.approx(np.array([[0, 0, -1], [0, 1, 0], [1, 0, 0]]), abs=1e-16)


def _potential(r):
    rn = np.linalg.norm(r)
    s2 = (r[2] / rn) ** 2
    return -wgs84.GM_M3_S2 / rn * (1 - wgs84.J2 * (wgs84.A_M / rn) ** 2 * (3 * s2 - 1) / 2)


def test_gravity_is_minus_the_j2_potentials_gradient():
    r = wgs84.geodetic_to_ecef(40.0, 25.0, 12000.0)
    d = 1.0  # m, on a 6.4e6 m radius
    grad = np.array([(_potential(r + d * e) - _potential(r - d * e)) / (2 * d) for e in np.eye(3)])
    assert wgs84.gravity_j2(r) == pytest.approx(-grad, rel=FD_REL)


def test_gravity_is_symmetric_about_the_spin_axis():
    """So gravity_j2 takes ECI positions as well as ECEF ones."""
    r = wgs84.geodetic_to_ecef(np.array([-30.0, 10.0]), np.array([5.0, 140.0]), 5000.0)
    c = wgs84.r_eci_from_ecef(1234.5)
    assert wgs84.gravity_j2(r @ c.T) == pytest.approx(wgs84.gravity_j2(r) @ c.T, rel=1e-14)


def test_effective_gravity_at_case_1s_start():
    """Issue #19: WGS-84 with J2 and the centrifugal term gives 9.7521 m/s^2 at
    30,000 ft over the equator (there the centrifugal term is radial)."""
    r = wgs84.geodetic_to_ecef(0.0, 0.0, 30000 * FT)
    g = wgs84.gravity_j2(r)
    effective = g + wgs84.OMEGA_RAD_S**2 * r
    assert np.linalg.norm(effective) == pytest.approx(9.7521, abs=5e-5)  # 4 decimals given


@needs_data
def test_gravity_matches_nasas_local_gravity():
    """localGravity is the J2 gravitation without the centrifugal term: at t = 0 of
    case 1 sims 03 to 06 agree with it to 1e-9 (the GM they used is WGS-84's)."""
    r = wgs84.geodetic_to_ecef(0.0, 0.0, 30000 * FT)
    g = np.linalg.norm(wgs84.gravity_j2(r))
    ref = nd.reference(1)
    for sim in ("03", "04", "05", "06"):
        assert ref.sims[sim]["local_gravity_m_s2"][0] == pytest.approx(g, rel=DATA_T0_REL)


def test_eci_rotation():
    assert wgs84.r_eci_from_ecef(0.0) == pytest.approx(np.eye(3), abs=0)
    t = np.array([0.0, 100.0, 86164.1])
    c = wgs84.r_eci_from_ecef(t)
    assert c.shape == (3, 3, 3)
    x = c @ np.array([1.0, 0.0, 0.0])  # ECEF x axis, seen in ECI
    assert np.degrees(np.arctan2(x[:, 1], x[:, 0])) == pytest.approx(
        nd.wrap_deg(np.degrees(wgs84.OMEGA_RAD_S * t)), abs=1e-6
    )
    # a point fixed in ECEF moves in ECI at omega x r
    r = np.array([6.4e6, 1.0e5, 2.0e5])
    dt = 1e-2
    v = (wgs84.r_eci_from_ecef(dt) @ r - wgs84.r_eci_from_ecef(-dt) @ r) / (2 * dt)
    assert v == pytest.approx(np.cross(wgs84.earth_rate_eci(), r), rel=FD_REL)


def test_euler_round_trip_and_axes():
    rng = np.random.default_rng(19)
    yaw = rng.uniform(-180, 180, 500)
    pitch = rng.uniform(-89.9, 89.9, 500)
    roll = rng.uniform(-180, 180, 500)
    c = wgs84.dcm_from_euler321(yaw, pitch, roll)
    assert np.einsum("nij,nkj->nik", c, c) == pytest.approx(np.broadcast_to(np.eye(3), c.shape))
    y2, p2, r2 = wgs84.euler321_from_dcm(c)
    assert np.abs(nd.wrap_deg(y2 - yaw)).max() < 1e-8
    assert np.abs(p2 - pitch).max() < 1e-8
    assert np.abs(nd.wrap_deg(r2 - roll)).max() < 1e-8
    # yaw 90: body x east; pitch 30: nose 30 deg up; roll 90: body y down
    assert wgs84.dcm_from_euler321(90, 0, 0)[:, 0] == pytest.approx([0, 1, 0], abs=1e-15)
    nose = wgs84.dcm_from_euler321(0, 30, 0)[:, 0]
    assert nose == pytest.approx([np.cos(np.radians(30)), 0, -0.5], abs=1e-15)
    assert wgs84.dcm_from_euler321(0, 0, 90)[:, 1] == pytest.approx([0, 0, 1], abs=1e-15)


def test_quaternion_round_trip():
    rng = np.random.default_rng(3)
    q = rng.normal(size=(400, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q[:4] = [[0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1], [1, 0, 0, 0]]  # w = 0: half turns
    q *= np.where(q[:, :1] < 0, -1, 1)
    c = wgs84.dcm_from_quat(q)
    assert np.linalg.det(c) == pytest.approx(np.ones(400))
    q2 = wgs84.quat_from_dcm(c)
    assert np.abs(wgs84.dcm_from_quat(q2) - c).max() < 1e-14
    same = np.abs(np.einsum("ni,ni->n", q2, q))  # q and -q are one rotation
    assert same == pytest.approx(np.ones(400), abs=1e-14)


@needs_data
def test_case_2_initial_body_rates():
    """Case 2 starts at (10, 20, 30) deg/s relative to inertial; the state carries
    them unchanged, and nesc_outputs gives NASA's t = 0 rates back."""
    st = nd.CASES[2].initial_state()
    assert np.degrees(st["omega_body_inertial_rad_s"]) == pytest.approx([10, 20, 30], rel=1e-15)
    out = _outputs_at_zero(st)
    sim = nd.reference(2).sims["05"]
    for key in ("p_deg_s", "q_deg_s", "r_deg_s"):
        assert out[key][0] == pytest.approx(sim[key][0], rel=1e-14)


@needs_data
def test_case_9_initial_state_is_nasas():
    """Zero rate relative to the Earth, yaw 90: -OMEGA about the body pitch axis
    relative to inertial. The inertial velocity adds OMEGA x r: sim 05 prints both."""
    st = nd.CASES[9].initial_state()
    w_deg = np.degrees(st["omega_body_inertial_rad_s"])
    assert w_deg == pytest.approx([0.0, -0.004178074132240403, 0.0], abs=1e-15)
    v_sim05 = np.array([1000.0, 2525.9221945457675, 0.0]) * FT  # eiVelocity_ft_s
    assert st["v_eci_m_s"] == pytest.approx(v_sim05, abs=1e-9)
    v1 = nd.CASES[1].initial_state()["v_eci_m_s"]
    assert v1 == pytest.approx(np.array([0.0, 1528.1098290457676, 0.0]) * FT, abs=1e-9)


def _outputs_at_zero(st):
    return wgs84.nesc_outputs(
        np.zeros(1),
        st["r_eci_m"][None],
        st["v_eci_m_s"][None],
        st["quat_eci_body_wxyz"][None],
        st["omega_body_inertial_rad_s"][None],
    )


def test_outputs_invert_the_initial_state():
    args = dict(lat_deg=-33.0, lon_deg=151.0, alt_m=1234.0)
    v_ned, euler, w = np.array([10.0, -20.0, 3.0]), np.array([-150.0, 20.0, 75.0]), np.ones(3)
    st = wgs84.initial_state(**args, v_ned_m_s=v_ned, euler_deg=euler, omega_body_rad_s=w)
    out = _outputs_at_zero(st)
    for key, value in args.items():
        assert out[key][0] == pytest.approx(value, abs=1e-9)
    assert [out[k][0] for k in ("v_north_m_s", "v_east_m_s", "v_down_m_s")] == pytest.approx(v_ned)
    assert [out[k][0] for k in ("yaw_deg", "pitch_deg", "roll_deg")] == pytest.approx(euler)
    assert [out[k][0] for k in ("p_deg_s", "q_deg_s", "r_deg_s")] == pytest.approx(np.degrees(w))


def test_a_body_fixed_to_the_earth_stays_put_in_the_outputs():
    """Carried round by the Earth for 6 h: the same latitude, longitude, height and
    attitude, and no velocity relative to the Earth."""
    st = wgs84.initial_state(
        50.0, 8.0, 300.0, np.zeros(3), np.array([30.0, 10.0, -5.0]), np.zeros(3), "earth"
    )
    t = np.array([0.0, 3600.0, 21600.0])
    c = wgs84.r_eci_from_ecef(t)
    r = c @ st["r_eci_m"]
    v = np.cross(wgs84.earth_rate_eci(), r)
    q = wgs84.quat_from_dcm(c @ wgs84.dcm_from_quat(st["quat_eci_body_wxyz"]))
    w = np.broadcast_to(st["omega_body_inertial_rad_s"], (3, 3))
    out = wgs84.nesc_outputs(t, r, v, q, w)
    for key, value in (("lat_deg", 50.0), ("lon_deg", 8.0), ("yaw_deg", 30.0)):
        assert out[key] == pytest.approx(np.full(3, value), abs=ANGLE_DEG)
    assert out["alt_m"] == pytest.approx(np.full(3, 300.0), abs=1e-6)
    for key in ("v_north_m_s", "v_east_m_s", "v_down_m_s"):
        assert np.abs(out[key]).max() < 1e-9


def test_air_velocity_of_a_body_at_rest_on_the_earth_is_zero():
    st = wgs84.initial_state(20.0, 30.0, 100.0, np.zeros(3), np.zeros(3), np.zeros(3))
    assert np.abs(wgs84.air_velocity_eci(st["r_eci_m"], st["v_eci_m_s"])).max() < 1e-12
    v = np.array([0.0, 304.8, -304.8])  # case 9: the airspeed is the Earth-relative speed
    st = wgs84.initial_state(0.0, 0.0, 0.0, v, np.zeros(3), np.zeros(3))
    v_air = wgs84.air_velocity_eci(st["r_eci_m"], st["v_eci_m_s"])
    assert np.linalg.norm(v_air) == pytest.approx(np.linalg.norm(v), rel=1e-15)


def test_omega_wrt_is_checked():
    with pytest.raises(ValueError, match="omega_wrt"):
        wgs84.initial_state(0, 0, 0, np.zeros(3), np.zeros(3), np.zeros(3), "body")


# --- the reference flight -------------------------------------------------------------

RTOL = 1e-12  # DOP853; the results below move by < 1e-6 of the tolerances at 1e-10
ATOL = np.r_[[1e-7] * 3, [1e-10] * 3, [1e-13] * 7]  # m, m/s, quaternion and rad/s


def _qmul(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ]
    )


def fly(case: int, *, air_relative: bool = True) -> dict[str, np.ndarray]:
    """One NESC case in ECI, 0..30 s, as `nesc_outputs` on the NASA grid.

    Rigid body, principal axes: r' = v; v' = gravity_j2(r) + drag / m with
    drag = -qbar S C_D v_air / |v_air| and v_air = v - OMEGA x r (still air turning
    with the Earth); q' = q (0, w) / 2 (body to ECI); I w' = M - w x I w with the
    damping moments of nd.Vehicle on the inertial body rates. US76 at the geodetic
    height, which ecef_to_geodetic reads off the ECI position directly (the
    ellipsoid is symmetric about z).
    """
    c, veh = nd.CASES[case], nd.CASES[case].vehicle
    st = c.initial_state()
    y0 = np.concatenate([st[k] for k in st])
    inertia = np.array(veh.inertia_kg_m2)
    damping = np.array(
        [veh.b_ref_m**2 * veh.clp, veh.c_ref_m**2 * veh.cmq, veh.b_ref_m**2 * veh.cnr]
    )

    def rhs(_t, y):
        r, v, q, w = y[:3], y[3:6], y[6:10], y[10:]
        acc, moment = wgs84.gravity_j2(r), np.zeros(3)
        if c.air:
            rho = float(us76(wgs84.ecef_to_geodetic(r)[2]).density_kg_m3)
            v_air = wgs84.air_velocity_eci(r, v) if air_relative else v
            speed = np.linalg.norm(v_air)
            acc = acc - 0.5 * rho * speed * v_air * veh.cd * veh.s_ref_m2 / veh.mass_kg
            moment = 0.25 * rho * speed * veh.s_ref_m2 * damping * w  # qbar S l C (w l / 2V)
        dw = (moment - np.cross(w, inertia * w)) / inertia
        return np.concatenate([v, acc, 0.5 * _qmul(q, np.r_[0.0, w]), dw])

    sol = solve_ivp(rhs, (0.0, 30.0), y0, "DOP853", t_eval=nd.GRID_S, rtol=RTOL, atol=ATOL)
    assert sol.success
    y = sol.y.T
    return wgs84.nesc_outputs(nd.GRID_S, y[:, :3], y[:, 3:6], y[:, 6:10], y[:, 10:])


@pytest.fixture(scope="module")
def refs():
    return {case: nd.reference(case) for case in nd.CASES}


@needs_data
@pytest.mark.parametrize("case", sorted(nd.CASES))
def test_reference_flight_meets_issue_19s_tolerances(case, refs):
    """Every variable within issue #19's tolerance of the NASA median at every 0.1 s
    of the 30 s (tolerances: nd.CASES[case].tolerance, from the issue)."""
    out = fly(case)
    rows = nd.compare(case, out, nd.GRID_S, ref=refs[case])
    assert len(rows) == 13
    failed = [r for r in rows if not r.passed]
    assert not failed, failed
    # and its local gravity is NASA's, over the whole flight (not a tolerance of the
    # issue: the sims agree to 9e-6 m/s^2, and the median to 1e-6 relative)
    g = refs[case].median["local_gravity_m_s2"]
    assert out["local_gravity_m_s2"] == pytest.approx(g, rel=1e-6)


@needs_data
def test_without_j2_case_1_fails(refs, monkeypatch):
    """The check can fail: a point-mass Earth drops case 1 metres away from NASA."""
    monkeypatch.setattr(wgs84, "J2", 0.0)
    rows = {r.variable: r for r in nd.compare(1, fly(1), nd.GRID_S, ref=refs[1])}
    assert not rows["alt_m"].passed
    assert rows["alt_m"].max_dev > 3.0


@needs_data
def test_drag_on_the_inertial_velocity_fails_case_9(refs):
    """The check can fail: drag on v_eci instead of v_eci - OMEGA x r (465 m/s of the
    Earth's rotation at the equator) throws the cannonball's east velocity off."""
    rows = {
        r.variable: r for r in nd.compare(9, fly(9, air_relative=False), nd.GRID_S, ref=refs[9])
    }
    assert not rows["v_east_m_s"].passed
    assert not rows["horizontal_m"].passed
