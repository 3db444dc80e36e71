"""When each spring ends its push: the first time its length reaches its free
length (the compressed length at the start plus its stroke, per world), on the
run's clock, interpolated linearly between the two steps around the crossing.
A spring pushes only while shorter than its free length (`build.mjcf_text`), so
this is the end of its stroke, the paper case's "stroke end"."""

from __future__ import annotations

import numpy as np


class StrokeEnds:
    """The stroke ends of S springs in N worlds.

    Args:
        tendons: (S,) each spring's tendon index in the model.
        free_m: (N, S) each spring's free length per world, m (S may be 0).
    """

    def __init__(self, tendons, free_m: np.ndarray) -> None:
        self.tendons = np.asarray(tendons, int)
        self.free = np.asarray(free_m, float)
        self.t_end = np.full(self.free.shape, np.inf)
        self.prev: tuple[float, np.ndarray] | None = None
        self.pending = bool(len(self.tendons))

    def update(self, t: float, ten_length: np.ndarray) -> None:
        """Take the step's tendon lengths (N, ntendon), m, at run time t, s."""
        if not self.pending:  # every world's spring has ended its stroke (or none)
            return
        length = np.asarray(ten_length)[:, self.tendons]
        reached = np.isinf(self.t_end) & (length >= self.free)
        if reached.any():
            if self.prev is None:
                self.t_end[reached] = t
            else:
                tp, lp = self.prev
                with np.errstate(divide="ignore", invalid="ignore"):
                    f = np.clip((self.free - lp) / (length - lp), 0.0, 1.0)
                self.t_end[reached] = np.where(lp >= self.free, t, tp + f * (t - tp))[reached]
            self.pending = bool(np.isinf(self.t_end).any())
        self.prev = (t, length.copy())
