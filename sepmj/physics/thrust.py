"""Residual booster thrust with an exponential tail-off."""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def thrust_at(t_s, level_n, tail_off_start_s, tail_off_time_constant_s, cutoff_time_s):
    """Thrust of one world at simulation time t, N (the one kernel).

    T = level for t < start, level * exp(-(t - start) / tau) after, 0 past cutoff.
    """
    if not t_s < cutoff_time_s:
        return 0.0
    return level_n * np.exp(-max(t_s - tail_off_start_s, 0.0) / tail_off_time_constant_s)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _fill(t_s, level, start, tau, cutoff, out):
    for k in range(out.shape[0]):
        out[k] = thrust_at(t_s, level[k], start[k], tau[k], cutoff[k])


def residual_thrust(
    t_s: float,
    level_n: np.ndarray | float,
    tail_off_start_s: np.ndarray | float,
    tail_off_time_constant_s: np.ndarray | float,
    cutoff_time_s: np.ndarray | float,
) -> np.ndarray:
    """Thrust magnitude along the booster axis at simulation time t.

    Args:
        t_s: simulation time, s.
        level_n, tail_off_start_s, tail_off_time_constant_s, cutoff_time_s:
            scalars or (N,), N and s.

    Returns:
        (N,) or scalar (the broadcast shape of the arguments), N.
    """
    args = np.broadcast_arrays(
        *(
            np.asarray(a, dtype=float)
            for a in (level_n, tail_off_start_s, tail_off_time_constant_s, cutoff_time_s)
        )
    )
    shape = args[0].shape
    flat = [np.ascontiguousarray(a.reshape(-1)) for a in args]
    out = np.empty(flat[0].size)
    _fill(float(t_s), *flat, out)
    return out.reshape(shape)
