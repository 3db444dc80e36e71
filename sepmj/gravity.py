"""Gravity of a spherical Earth, in the launch-site frame.

The launch-site frame has its origin on the ground at the launch site, x
downrange, y cross-range, z up; Earth's centre is at (0, 0, -R). R and GM are
those of the US Standard Atmosphere 1976 (r0 = 6356766 m, g0 = 9.80665 m/s^2), so
gravity and the atmosphere's geopotential altitude agree.
"""

from __future__ import annotations

import numpy as np

G0_M_S2 = 9.80665
R_EARTH_M = 6356766.0
GM_M3_S2 = G0_M_S2 * R_EARTH_M**2


def gravity_accel(pos_m: np.ndarray) -> np.ndarray:
    """Gravitational acceleration at launch-frame positions.

    Args:
        pos_m: (..., 3) m, launch-site frame.

    Returns:
        (..., 3) m/s^2, pointing to Earth's centre, magnitude GM/r^2.
    """
    rc = np.array(pos_m, dtype=float, copy=True)
    rc[..., 2] += R_EARTH_M
    r2 = rc[..., 0] ** 2 + rc[..., 1] ** 2 + rc[..., 2] ** 2
    return (-GM_M3_S2 / (r2 * np.sqrt(r2)))[..., None] * rc
