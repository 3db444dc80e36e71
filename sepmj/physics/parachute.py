"""Parachute drag area schedule: bag, reefed and full stages (paper Eq. 5.7).

Before line stretch only the deployment bag drags. From line stretch the canopy
fills to the reefed S*C_D over reefed_fill_time_s; from disreef (or from the end
of reefed filling, if later) it fills on to the full S*C_D over full_fill_time_s.
Filling follows (t/t_fill)^n, the classic inflation-curve form (Knacke,
Parachute Recovery Systems Design Manual, 1992, ch. 5).
"""

from __future__ import annotations

import numba
import numpy as np

# Phase codes, shared with the timeline and the recordings.
STOWED, BAG, REEFED, FULL = 0, 1, 2, 3
PHASE_NAMES = ("stowed", "bag", "reefed", "full")


@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def drag_area_at(
    t_s,
    ejected,
    t_line_stretch_s,
    t_disreef_s,
    bag_cd_s_m2,
    reefed_cd_s_m2,
    full_cd_s_m2,
    reefed_fill_time_s,
    full_fill_time_s,
    fill_exponent,
    cd_s_scale,
):
    """S*C_D (m^2) and phase code of one world at time t (the one kernel)."""
    if not ejected:
        return 0.0, STOWED
    if not t_s >= t_line_stretch_s:
        return bag_cd_s_m2 * cd_s_scale, BAG
    reef = reefed_cd_s_m2 * min((t_s - t_line_stretch_s) / reefed_fill_time_s, 1.0) ** fill_exponent
    t_full = max(t_disreef_s, t_line_stretch_s + reefed_fill_time_s)
    if t_s >= t_full:
        frac = min((t_s - t_full) / full_fill_time_s, 1.0) ** fill_exponent
        canopy = reefed_cd_s_m2 + (full_cd_s_m2 - reefed_cd_s_m2) * frac
        phase = FULL
    else:
        canopy = reef
        phase = REEFED
    return max(canopy, bag_cd_s_m2) * cd_s_scale, phase


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _fill(t_s, ejected, t_ls, t_dr, bag, reefed, full, rfill, ffill, expo, scale, cds, phase):
    for k in range(cds.shape[0]):
        cds[k], phase[k] = drag_area_at(
            t_s,
            ejected[k],
            t_ls[k],
            t_dr[k],
            bag[k],
            reefed[k],
            full[k],
            rfill[k],
            ffill[k],
            expo[k],
            scale[k],
        )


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

    def col(x):
        return np.ascontiguousarray(np.broadcast_to(np.asarray(x, dtype=float), (n,)))

    cds, phase = np.empty(n), np.empty(n, np.int64)
    _fill(
        float(t_s),
        np.ascontiguousarray(ejected, dtype=np.bool_),
        *(
            col(x)
            for x in (
                t_line_stretch_s,
                t_disreef_s,
                bag_cd_s_m2,
                reefed_cd_s_m2,
                full_cd_s_m2,
                reefed_fill_time_s,
                full_fill_time_s,
                fill_exponent,
                cd_s_scale,
            )
        ),
        cds,
        phase,
    )
    return cds, phase
