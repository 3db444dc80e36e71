"""Parachute drag area schedule: bag, reefed and full stages (paper Eq. 5.7).

Before line stretch only the deployment bag drags. From line stretch the canopy
fills to the reefed S*C_D over reefed_fill_time_s; from disreef (or from the end
of reefed filling, if later) it fills on to the full S*C_D over full_fill_time_s.
Filling follows (t/t_fill)^n, the classic inflation-curve form (Knacke,
Parachute Recovery Systems Design Manual, 1992, ch. 5).
"""

from __future__ import annotations

import numpy as np

# Phase codes, shared with the timeline and the recordings.
STOWED, BAG, REEFED, FULL = 0, 1, 2, 3
PHASE_NAMES = ("stowed", "bag", "reefed", "full")


def drag_area(
    t_s: float,
    ejected: np.ndarray,
    t_line_stretch_s: np.ndarray,
    t_disreef_s: np.ndarray,
    bag_cd_s_m2: np.ndarray | float,
    reefed_cd_s_m2: np.ndarray | float,
    full_cd_s_m2: np.ndarray | float,
    reefed_fill_time_s: np.ndarray | float,
    full_fill_time_s: np.ndarray | float,
    fill_exponent: np.ndarray | float,
    cd_s_scale: np.ndarray | float,
) -> tuple[np.ndarray, np.ndarray]:
    """Drag area S*C_D and phase code of each world at time t.

    Args:
        t_s: simulation time, s.
        ejected: (N,) bool, bag ejected.
        t_line_stretch_s: (N,) s, time of line stretch, inf if not yet.
        t_disreef_s: (N,) s, scheduled disreef time.
        Other args: scalars or (N,), the scenario's parachute values.

    Returns:
        cd_s_m2 (N,) m^2 and phase (N,) int.
    """
    n = np.shape(ejected)[0]
    stretched = ejected & (t_s >= t_line_stretch_s)
    dt_r = np.where(stretched, t_s - t_line_stretch_s, 0.0)
    reef = reefed_cd_s_m2 * np.minimum(dt_r / reefed_fill_time_s, 1.0) ** fill_exponent
    t_full = np.maximum(t_disreef_s, t_line_stretch_s + reefed_fill_time_s)
    opening = stretched & (t_s >= t_full)
    dt_f = np.where(opening, t_s - t_full, 0.0)
    frac = np.minimum(dt_f / full_fill_time_s, 1.0) ** fill_exponent
    canopy = np.where(opening, reefed_cd_s_m2 + (full_cd_s_m2 - reefed_cd_s_m2) * frac, reef)
    cds = np.where(stretched, np.maximum(canopy, bag_cd_s_m2), np.where(ejected, bag_cd_s_m2, 0.0))
    phase = np.full(n, STOWED)
    phase = np.where(ejected, BAG, phase)
    phase = np.where(stretched, REEFED, phase)
    phase = np.where(opening, FULL, phase)
    return cds * cd_s_scale, phase
