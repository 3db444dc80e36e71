"""The rotating WGS-84 Earth with J2 gravity, as NASA's NESC check cases define it.

Reference: E. B. Jackson et al., *Check-Cases for Verification of 6-Degree-of-Freedom
Flight Vehicle Simulations*, NASA/TM-2015-218675 (2015), and NIMA TR8350.2 for WGS-84.

Frames (all right-handed, axes as columns of the direction-cosine matrices):

- ECEF: Earth-centred, Earth-fixed; z along the spin axis, x through (lat 0, lon 0).
- ECI: Earth-centred inertial, equal to ECEF at t = 0. ECEF turns by +OMEGA_RAD_S
  about the common z axis, so after t seconds a vector r_ecef is r_eci = C r_ecef
  with C = r_eci_from_ecef(t).
- NED: local north-east-down at a geodetic latitude and longitude (down along the
  ellipsoid normal).
- body: the vehicle's axes; attitude is C_eci_body, with quaternion (w, x, y, z)
  in MuJoCo's convention (the rotation that takes body coordinates to ECI ones).

Every function is pure numpy and broadcasts over leading axes: a (..., 3) vector
input gives (..., 3) or (...) outputs, a (..., 3, 3) matrix acts on the last two
axes. Angles in names ending in _deg are degrees, everything else SI. The
exceptions are the compiled one-point kernels the vehicle engine's force pass
calls (`gravity_j2_at`, `geodetic_alt_at`): the same formulas on one point's
three floats, tested equal to the numpy ones.
"""

from __future__ import annotations

import numba
import numpy as np

from sepmj.physics.attitude import (  # re-exported: part of this module's interface
    dcm_from_euler321,
    dcm_from_quat,
    euler321_from_dcm,
    quat_from_dcm,
)

__all__ = [
    "A_M",
    "B_M",
    "E2",
    "EP2",
    "F",
    "GM_M3_S2",
    "J2",
    "OMEGA_RAD_S",
    "air_velocity_eci",
    "c_ecef_ned",
    "dcm_from_euler321",
    "dcm_from_quat",
    "earth_rate_eci",
    "ecef_to_geodetic",
    "euler321_from_dcm",
    "geodetic_alt_at",
    "geodetic_to_ecef",
    "gravity_j2",
    "gravity_j2_at",
    "initial_state",
    "nesc_outputs",
    "quat_from_dcm",
    "r_eci_from_ecef",
    "radii_of_curvature",
]

A_M = 6378137.0
"""m, WGS-84 semi-major (equatorial) axis."""
F = 1.0 / 298.257223563
"""WGS-84 flattening (dimensionless)."""
OMEGA_RAD_S = 7.292115e-5
"""rad/s, Earth's rotation rate about ECEF/ECI z (WGS-84; NESC's 0.004178073 deg/s)."""
GM_M3_S2 = 3.986004418e14
"""m^3/s^2, WGS-84's gravitational parameter. The NESC report prints 1.4076443e16
ft^3/s^2 (3.9860048e14 m^3/s^2) and its README 3.986004e14; the published data use
this value: case 1's localGravity at t = 0 of sims 03 to 06 gives GM = 3.9860044180e14
back to 11 digits with this module's J2 field (tests/test_wgs84.py). The three values
differ by 2e-7 relative at most, 1 mm over case 1's 4.4 km fall."""
J2 = 1.08262982e-3
"""Second zonal harmonic (dimensionless), as NESC gives it."""
B_M = A_M * (1.0 - F)
"""m, semi-minor (polar) axis."""
E2 = F * (2.0 - F)
"""First eccentricity squared, (a^2 - b^2) / a^2."""
EP2 = E2 / (1.0 - E2)
"""Second eccentricity squared, (a^2 - b^2) / b^2."""

_Z = np.array([0.0, 0.0, 1.0])
_GEODETIC_ITERATIONS = 4  # Bowring: at |h| < 100 km, 2e-9 m (double precision) after 3


def _mv(m: np.ndarray, v: np.ndarray) -> np.ndarray:
    """(..., 3, 3) @ (..., 3) -> (..., 3), broadcast."""
    return np.einsum("...ij,...j->...i", m, v)


def _mt(m: np.ndarray) -> np.ndarray:
    """Transpose of the last two axes."""
    return np.swapaxes(m, -1, -2)


def earth_rate_eci() -> np.ndarray:
    """Earth's rotation vector, (3,) rad/s: (0, 0, OMEGA) in ECI and in ECEF alike."""
    return OMEGA_RAD_S * _Z


def radii_of_curvature(lat_deg: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
    """Meridian and prime-vertical radii of curvature of the ellipsoid.

    Args:
        lat_deg: (...) deg, geodetic latitude.

    Returns:
        (M_m, N_m): (...) m each. A small change of latitude d(lat) at height h moves
        (M + h) d(lat) north; a change of longitude d(lon) moves (N + h) cos(lat) d(lon)
        east (angles in radians).
    """
    s = np.sin(np.radians(lat_deg))
    w2 = 1.0 - E2 * s * s
    n = A_M / np.sqrt(w2)
    return n * (1.0 - E2) / w2, n


def geodetic_to_ecef(
    lat_deg: np.ndarray | float, lon_deg: np.ndarray | float, alt_m: np.ndarray | float
) -> np.ndarray:
    """ECEF position of geodetic coordinates.

    Args:
        lat_deg: (...) deg, geodetic latitude.
        lon_deg: (...) deg, longitude (east positive).
        alt_m: (...) m, height above the ellipsoid along its normal.

    Returns:
        (..., 3) m, ECEF position (the three inputs broadcast together).
    """
    lat, lon = np.radians(lat_deg), np.radians(lon_deg)
    h = np.asarray(alt_m, dtype=float)
    sl, cl = np.sin(lat), np.cos(lat)
    n = A_M / np.sqrt(1.0 - E2 * sl * sl)
    return np.stack(
        np.broadcast_arrays(
            (n + h) * cl * np.cos(lon), (n + h) * cl * np.sin(lon), (n * (1.0 - E2) + h) * sl
        ),
        axis=-1,
    )


def ecef_to_geodetic(r_ecef_m: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Geodetic coordinates of ECEF positions (Bowring's iteration on the parametric latitude).

    Four fixed iterations from Bowring's start; the round trip with `geodetic_to_ecef`
    is exact to 2e-9 m or better at heights from -1 km to 100 km, pole to equator
    (tests/test_wgs84.py). Not meant for points near the Earth's centre.

    Args:
        r_ecef_m: (..., 3) m, ECEF position.

    Returns:
        (lat_deg, lon_deg, alt_m): (...) each; latitude in [-90, 90], longitude in
        (-180, 180], height above the ellipsoid along its normal.
    """
    r = np.asarray(r_ecef_m, dtype=float)
    x, y, z = r[..., 0], r[..., 1], r[..., 2]
    p = np.hypot(x, y)
    u = np.arctan2(z * A_M, p * B_M)  # parametric latitude, Bowring's start
    for _ in range(_GEODETIC_ITERATIONS):
        lat = np.arctan2(z + EP2 * B_M * np.sin(u) ** 3, p - E2 * A_M * np.cos(u) ** 3)
        u = np.arctan2((1.0 - F) * np.sin(lat), np.cos(lat))
    sl, cl = np.sin(lat), np.cos(lat)
    h = p * cl + z * sl - A_M * np.sqrt(1.0 - E2 * sl * sl)
    return np.degrees(lat), np.degrees(np.arctan2(y, x)), h


def c_ecef_ned(lat_deg: np.ndarray | float, lon_deg: np.ndarray | float) -> np.ndarray:
    """Direction cosines of local NED in ECEF: v_ecef = C @ v_ned.

    Args:
        lat_deg: (...) deg, geodetic latitude.
        lon_deg: (...) deg, longitude.

    Returns:
        (..., 3, 3): columns are the north, east and down unit vectors in ECEF.
    """
    lat, lon = np.radians(lat_deg), np.radians(lon_deg)
    sl, cl, so, co = np.sin(lat), np.cos(lat), np.sin(lon), np.cos(lon)
    sl, cl, so, co = np.broadcast_arrays(sl, cl, so, co)
    zero = np.zeros_like(sl)
    north = np.stack([-sl * co, -sl * so, cl], axis=-1)
    east = np.stack([-so, co, zero], axis=-1)
    down = np.stack([-cl * co, -cl * so, -sl], axis=-1)
    return np.stack([north, east, down], axis=-1)


def gravity_j2(r_m: np.ndarray) -> np.ndarray:
    """Gravitational acceleration of the J2 Earth (no centrifugal term).

    g = -GM r / |r|^3 [1 + 1.5 J2 (a/|r|)^2 (k - 5 z^2/|r|^2)], k = 1 for x and y and
    k = 3 for z. The field is symmetric about the spin axis, so the same call serves
    ECEF positions and ECI positions (the two frames differ by a turn about z): pass
    either, and the result is in the frame of the input.

    Args:
        r_m: (..., 3) m, position from the Earth's centre, ECEF or ECI.

    Returns:
        (..., 3) m/s^2, in the input's frame.
    """
    r = np.asarray(r_m, dtype=float)
    r2 = np.einsum("...i,...i->...", r, r)
    rn = np.sqrt(r2)
    zr2 = r[..., 2] ** 2 / r2
    c = 1.5 * J2 * A_M * A_M / r2
    s = -GM_M3_S2 / (r2 * rn)
    g = np.empty(np.broadcast_shapes(r.shape))
    g[..., 0] = s * r[..., 0] * (1.0 + c * (1.0 - 5.0 * zr2))
    g[..., 1] = s * r[..., 1] * (1.0 + c * (1.0 - 5.0 * zr2))
    g[..., 2] = s * r[..., 2] * (1.0 + c * (3.0 - 5.0 * zr2))
    return g


@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def gravity_j2_at(x_m: float, y_m: float, z_m: float) -> tuple[float, float, float]:
    """`gravity_j2` at one point, m/s^2: the compiled kernel of the engine's force pass.

    The same formula, term for term, on the point's three coordinates (ECEF or ECI;
    the result is in the frame of the input).
    """
    r2 = x_m * x_m + y_m * y_m + z_m * z_m
    rn = np.sqrt(r2)
    zr2 = z_m * z_m / r2
    c = 1.5 * J2 * A_M * A_M / r2
    s = -GM_M3_S2 / (r2 * rn)
    return (
        s * x_m * (1.0 + c * (1.0 - 5.0 * zr2)),
        s * y_m * (1.0 + c * (1.0 - 5.0 * zr2)),
        s * z_m * (1.0 + c * (3.0 - 5.0 * zr2)),
    )


@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def geodetic_alt_at(x_m: float, y_m: float, z_m: float) -> float:
    """The geodetic height of one point, m: `ecef_to_geodetic`'s altitude, compiled.

    Bowring's iteration with the same start and the same number of iterations. An
    ECI position gives the same height as the ECEF one (the ellipsoid is symmetric
    about z), so the force pass passes its ECI positions directly.
    """
    p = np.sqrt(x_m * x_m + y_m * y_m)
    u = np.arctan2(z_m * A_M, p * B_M)
    lat = 0.0
    for _ in range(_GEODETIC_ITERATIONS):
        su, cu = np.sin(u), np.cos(u)
        lat = np.arctan2(z_m + EP2 * B_M * su * su * su, p - E2 * A_M * cu * cu * cu)
        u = np.arctan2((1.0 - F) * np.sin(lat), np.cos(lat))
    sl, cl = np.sin(lat), np.cos(lat)
    return p * cl + z_m * sl - A_M * np.sqrt(1.0 - E2 * sl * sl)


def air_velocity_eci(r_eci_m: np.ndarray, v_eci_m_s: np.ndarray) -> np.ndarray:
    """Velocity relative to still air that turns with the Earth, in ECI.

    v_air = v - OMEGA x r. Its length is the airspeed; with the geodetic height,
    which `ecef_to_geodetic` reads off an ECI position as well as an ECEF one (the
    ellipsoid is symmetric about z; only the longitude differs), it is all that
    drag and damping need.

    Args:
        r_eci_m: (..., 3) m, ECI position.
        v_eci_m_s: (..., 3) m/s, inertial velocity in ECI.

    Returns:
        (..., 3) m/s, in ECI axes.
    """
    return np.asarray(v_eci_m_s, dtype=float) - np.cross(earth_rate_eci(), r_eci_m)


def r_eci_from_ecef(t_s: np.ndarray | float) -> np.ndarray:
    """Rotation from ECEF to ECI coordinates after t seconds: r_eci = C @ r_ecef.

    Args:
        t_s: (...) s since the epoch at which ECI and ECEF coincide.

    Returns:
        (..., 3, 3), a turn of OMEGA_RAD_S * t about z.
    """
    th = OMEGA_RAD_S * np.asarray(t_s, dtype=float)
    c, s = np.cos(th), np.sin(th)
    zero, one = np.zeros_like(th), np.ones_like(th)
    return np.stack(
        [np.stack([c, -s, zero], -1), np.stack([s, c, zero], -1), np.stack([zero, zero, one], -1)],
        axis=-2,
    )


def initial_state(
    lat_deg: float,
    lon_deg: float,
    alt_m: float,
    v_ned_m_s: np.ndarray,
    euler_deg: np.ndarray,
    omega_body_rad_s: np.ndarray,
    omega_wrt: str = "inertial",
) -> dict[str, np.ndarray]:
    """The ECI state at t = 0 (ECI = ECEF then) of a vehicle given the NESC way.

    Args:
        lat_deg, lon_deg: deg, geodetic latitude and longitude.
        alt_m: m, geodetic height above the ellipsoid.
        v_ned_m_s: (3,) m/s, velocity relative to the Earth in local NED.
        euler_deg: (3,) deg, (yaw, pitch, roll) 3-2-1 relative to local NED.
        omega_body_rad_s: (3,) rad/s, body rates (p, q, r) in body axes.
        omega_wrt: "inertial" if omega_body_rad_s is relative to inertial space,
            "earth" if relative to the Earth (ECEF); the Earth's rate, in body axes,
            is then added.

    Returns:
        dict with r_eci_m (3,) m; v_eci_m_s (3,) m/s, inertial velocity, i.e. the
        Earth-relative velocity plus OMEGA x r; quat_eci_body_wxyz (4,), body to ECI;
        omega_body_inertial_rad_s (3,) rad/s, in body axes.

    Raises:
        ValueError: if omega_wrt is neither "inertial" nor "earth".
    """
    if omega_wrt not in ("inertial", "earth"):
        raise ValueError(f"omega_wrt must be 'inertial' or 'earth', got {omega_wrt!r}")
    r = geodetic_to_ecef(lat_deg, lon_deg, alt_m)
    c_en = c_ecef_ned(lat_deg, lon_deg)
    v = c_en @ np.asarray(v_ned_m_s, dtype=float) + np.cross(earth_rate_eci(), r)
    c_eb = c_en @ dcm_from_euler321(*np.asarray(euler_deg, dtype=float))
    w = np.asarray(omega_body_rad_s, dtype=float).copy()
    if omega_wrt == "earth":
        w = w + c_eb.T @ earth_rate_eci()
    return {
        "r_eci_m": r,
        "v_eci_m_s": v,
        "quat_eci_body_wxyz": quat_from_dcm(c_eb),
        "omega_body_inertial_rad_s": w,
    }


def nesc_outputs(
    t_s: np.ndarray,
    r_eci_m: np.ndarray,
    v_eci_m_s: np.ndarray,
    quat_eci_body_wxyz: np.ndarray,
    omega_body_inertial_rad_s: np.ndarray,
) -> dict[str, np.ndarray]:
    """NESC's output variables of an ECI trajectory, in SI (angles in degrees).

    Args:
        t_s: (T,) s since the epoch (ECI = ECEF at t = 0).
        r_eci_m: (T, 3) m, position in ECI.
        v_eci_m_s: (T, 3) m/s, inertial velocity in ECI.
        quat_eci_body_wxyz: (T, 4), body to ECI.
        omega_body_inertial_rad_s: (T, 3) rad/s, body rates wrt inertial in body axes.

    Returns:
        dict of (T,) arrays: lat_deg, lon_deg, alt_m (geodetic; NESC's latitude_deg,
        longitude_deg and altitudeMsl, which is the height above the ellipsoid);
        v_north_m_s, v_east_m_s, v_down_m_s (velocity relative to the Earth in local
        NED, feVelocity); yaw_deg, pitch_deg, roll_deg (3-2-1 relative to local NED,
        eulerAngle); p_deg_s, q_deg_s, r_deg_s (body rates wrt inertial in body axes,
        bodyAngularRateWrtEi); local_gravity_m_s2 (|gravity_j2|, without the
        centrifugal term, localGravity).
    """
    c_ie = r_eci_from_ecef(t_s)
    c_ei = _mt(c_ie)
    r = _mv(c_ei, np.asarray(r_eci_m, dtype=float))
    v_rel = _mv(c_ei, np.asarray(v_eci_m_s, dtype=float)) - np.cross(earth_rate_eci(), r)
    lat, lon, alt = ecef_to_geodetic(r)
    c_ne = _mt(c_ecef_ned(lat, lon))
    v_ned = _mv(c_ne, v_rel)
    c_nb = c_ne @ c_ei @ dcm_from_quat(quat_eci_body_wxyz)
    yaw, pitch, roll = euler321_from_dcm(c_nb)
    w = np.degrees(np.asarray(omega_body_inertial_rad_s, dtype=float))
    return {
        "lat_deg": lat,
        "lon_deg": lon,
        "alt_m": alt,
        "v_north_m_s": v_ned[..., 0],
        "v_east_m_s": v_ned[..., 1],
        "v_down_m_s": v_ned[..., 2],
        "yaw_deg": yaw,
        "pitch_deg": pitch,
        "roll_deg": roll,
        "p_deg_s": w[..., 0],
        "q_deg_s": w[..., 1],
        "r_deg_s": w[..., 2],
        "local_gravity_m_s2": np.linalg.norm(gravity_j2(r), axis=-1),
    }
