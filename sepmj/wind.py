"""Horizontal wind profile against altitude."""

from __future__ import annotations

import numpy as np


def wind_velocity(
    alt_m: np.ndarray,
    altitude_m: np.ndarray,
    speed_m_s: np.ndarray,
    direction_from_deg: np.ndarray,
    azimuth_deg: float,
) -> np.ndarray:
    """Wind velocity in the launch-site frame, interpolated linearly in altitude.

    Args:
        alt_m: (N,) m, altitudes to evaluate at (held constant outside the table).
        altitude_m, speed_m_s, direction_from_deg: (K,) the profile; direction is the
            compass bearing the wind blows FROM, deg.
        azimuth_deg: bearing of the frame's x axis, deg.

    Returns:
        (N, 3) m/s, horizontal (z = 0).
    """
    alt = np.asarray(alt_m, dtype=float)
    # interpolate the vector components, so a veering wind turns smoothly
    to_bearing = np.radians(np.asarray(direction_from_deg, dtype=float) + 180.0)
    ang = np.radians(azimuth_deg) - to_bearing  # angle counter-clockwise from +x
    sp = np.asarray(speed_m_s, dtype=float)
    wx = np.interp(alt, altitude_m, sp * np.cos(ang))
    wy = np.interp(alt, altitude_m, sp * np.sin(ang))
    return np.stack([wx, wy, np.zeros_like(wx)], axis=-1)
