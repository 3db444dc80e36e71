"""Gravity of a spherical Earth, in the launch-site frame.

The launch-site frame has its origin on the ground at the launch site, x
downrange, y cross-range, z up; Earth's centre is at (0, 0, -R). R and GM are
those of the US Standard Atmosphere 1976 (r0 = 6356766 m, g0 = 9.80665 m/s^2), so
gravity and the atmosphere's geopotential altitude agree.
"""

from __future__ import annotations

import numba
import numpy as np

G0_M_S2 = 9.80665
R_EARTH_M = 6356766.0
GM_M3_S2 = G0_M_S2 * R_EARTH_M**2


@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def accel_at(x_m: float, y_m: float, z_m: float) -> tuple[float, float, float]:
    """Gravitational acceleration at one launch-frame point, m/s^2 (the one kernel)."""
    zc = z_m + R_EARTH_M
    r2 = x_m * x_m + y_m * y_m + zc * zc
    s = -GM_M3_S2 / (r2 * np.sqrt(r2))
    return s * x_m, s * y_m, s * zc


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _fill(pos, out):
    for k in range(pos.shape[0]):
        out[k, 0], out[k, 1], out[k, 2] = accel_at(pos[k, 0], pos[k, 1], pos[k, 2])


def gravity_accel(pos_m: np.ndarray) -> np.ndarray:
    """Gravitational acceleration at launch-frame positions.

    Args:
        pos_m: (..., 3) m, launch-site frame.

    Returns:
        (..., 3) m/s^2, pointing to Earth's centre, magnitude GM/r^2.
    """
    pos = np.asarray(pos_m, dtype=float)
    flat = np.ascontiguousarray(pos.reshape(-1, 3))
    out = np.empty_like(flat)
    _fill(flat, out)
    return out.reshape(pos.shape)
