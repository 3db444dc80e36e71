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


@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def impulse_at(tau_s, level_n, tail_off_start_s, tail_off_time_constant_s, cutoff_time_s):
    """The exponential law's impulse from tau = 0 to tau_s, N s (zero thrust before 0).

    The integral of `thrust_at` over [0, min(tau_s, cutoff)]: level for the
    constant part, level tau (1 - exp(-(x - start) / tau)) for the tail-off.
    """
    x = min(max(tau_s, 0.0), cutoff_time_s)
    flat = min(x, tail_off_start_s)
    tail = max(x - tail_off_start_s, 0.0)
    tc = tail_off_time_constant_s
    return level_n * (flat - tc * np.expm1(-tail / tc))


@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def table_impulse_at(tau_s, time_s, thrust_n, n):
    """A thrust table's impulse from its first time to tau_s, N s: the exact
    integral of its linear interpolation (zero before the first time, the
    total after the last). time_s, thrust_n: (>= n,) rows, the first n used.
    """
    total = 0.0
    for i in range(n - 1):
        t0, t1 = time_s[i], time_s[i + 1]
        if tau_s <= t0:
            break
        f0, f1 = thrust_n[i], thrust_n[i + 1]
        if tau_s >= t1:
            total += 0.5 * (t1 - t0) * (f0 + f1)
        else:
            fx = f0 + (tau_s - t0) / (t1 - t0) * (f1 - f0)
            total += 0.5 * (tau_s - t0) * (f0 + fx)
            break
    return total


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
