"""Residual booster thrust with an exponential tail-off."""

from __future__ import annotations

import numpy as np


def residual_thrust(
    t_s: float,
    level_n: np.ndarray | float,
    tail_off_start_s: np.ndarray | float,
    tail_off_time_constant_s: np.ndarray | float,
    cutoff_time_s: np.ndarray | float,
) -> np.ndarray:
    """Thrust magnitude along the booster axis at simulation time t.

    T = level for t < start, level * exp(-(t - start) / tau) after, 0 past cutoff.

    Returns:
        (N,) or scalar, N.
    """
    decay = np.exp(-np.maximum(t_s - np.asarray(tail_off_start_s), 0.0) / tail_off_time_constant_s)
    return np.where(t_s < cutoff_time_s, np.asarray(level_n) * decay, 0.0)
