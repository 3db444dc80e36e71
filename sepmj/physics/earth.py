"""Earth rotation seen from the rotating launch-site frame.

Apparent accelerations on a body moving in the (rotating) launch-site frame:
Coriolis -2 w x v and centrifugal -w x (w x r_c), r_c measured from Earth's centre.
The rotation of the frame's own axes is neglected for the bodies' attitude
dynamics (|w| = 7.3e-5 rad/s against body rates of order 0.1 rad/s and more).
"""

from __future__ import annotations

import numba
import numpy as np

from sepmj.physics.gravity import R_EARTH_M

OMEGA_EARTH_RAD_S = 7.292115e-5


def earth_rate(latitude_deg: float, azimuth_deg: float) -> np.ndarray:
    """Earth's rotation vector in the launch-site frame.

    Args:
        latitude_deg: geodetic latitude of the site, deg.
        azimuth_deg: bearing of the frame's x axis (downrange), deg from north, clockwise.

    Returns:
        (3,) rad/s. With x north it is W(cos(lat), 0, sin(lat)); with x east
        W(0, cos(lat), sin(lat)).
    """
    lat = np.radians(latitude_deg)
    az = np.radians(azimuth_deg)
    north = OMEGA_EARTH_RAD_S * np.cos(lat)
    # the north unit vector in (x, y): x has bearing az, y has bearing az - 90
    return np.array([north * np.cos(az), north * np.sin(az), OMEGA_EARTH_RAD_S * np.sin(lat)])


@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def accel_at(x, y, z, vx, vy, vz, w):
    """Coriolis plus centrifugal acceleration at one point, m/s^2 (the one kernel).

    Args:
        x, y, z: m, launch-site frame; vx, vy, vz: m/s relative to it;
        w: (3,) rad/s, Earth's rotation in the same frame.
    """
    w0, w1, w2 = w[0], w[1], w[2]
    zc = z + R_EARTH_M
    # w x v and w x r_c
    cv0, cv1, cv2 = w1 * vz - w2 * vy, w2 * vx - w0 * vz, w0 * vy - w1 * vx
    cr0, cr1, cr2 = w1 * zc - w2 * y, w2 * x - w0 * zc, w0 * y - w1 * x
    # w x (w x r_c)
    cc0, cc1, cc2 = w1 * cr2 - w2 * cr1, w2 * cr0 - w0 * cr2, w0 * cr1 - w1 * cr0
    return -2.0 * cv0 - cc0, -2.0 * cv1 - cc1, -2.0 * cv2 - cc2


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _fill(pos, vel, w, out):
    for k in range(pos.shape[0]):
        out[k, 0], out[k, 1], out[k, 2] = accel_at(
            pos[k, 0], pos[k, 1], pos[k, 2], vel[k, 0], vel[k, 1], vel[k, 2], w
        )


def apparent_accel(pos_m: np.ndarray, vel_m_s: np.ndarray, omega_rad_s: np.ndarray) -> np.ndarray:
    """Coriolis plus centrifugal acceleration.

    Args:
        pos_m: (..., 3) m, launch-site frame.
        vel_m_s: (..., 3) m/s, velocity relative to the rotating frame.
        omega_rad_s: (3,) rad/s, Earth's rotation in the same frame.

    Returns:
        (..., 3) m/s^2.
    """
    pos, vel = np.broadcast_arrays(np.asarray(pos_m, float), np.asarray(vel_m_s, float))
    shape = pos.shape
    p = np.ascontiguousarray(pos.reshape(-1, 3))
    v = np.ascontiguousarray(vel.reshape(-1, 3))
    out = np.empty_like(p)
    _fill(p, v, np.ascontiguousarray(omega_rad_s, dtype=float), out)
    return out.reshape(shape)
