"""Earth rotation seen from the rotating launch-site frame.

Apparent accelerations on a body moving in the (rotating) launch-site frame:
Coriolis -2 w x v and centrifugal -w x (w x r_c), r_c measured from Earth's centre.
The rotation of the frame's own axes is neglected for the bodies' attitude
dynamics (|w| = 7.3e-5 rad/s against body rates of order 0.1 rad/s and more).
"""

from __future__ import annotations

import numpy as np

from sepmj import vec
from sepmj.gravity import R_EARTH_M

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


def apparent_accel(pos_m: np.ndarray, vel_m_s: np.ndarray, omega_rad_s: np.ndarray) -> np.ndarray:
    """Coriolis plus centrifugal acceleration.

    Args:
        pos_m: (..., 3) m, launch-site frame.
        vel_m_s: (..., 3) m/s, velocity relative to the rotating frame.
        omega_rad_s: (3,) rad/s, Earth's rotation in the same frame.

    Returns:
        (..., 3) m/s^2.
    """
    rc = np.array(pos_m, dtype=float, copy=True)
    rc[..., 2] += R_EARTH_M
    w = np.broadcast_to(omega_rad_s, np.shape(vel_m_s))
    return -2.0 * vec.cross(w, vel_m_s) - vec.cross(w, vec.cross(w, rc))
