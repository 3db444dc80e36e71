"""Each listed pair's measurements, step by step: d_rel, clearance and their events.

Recontact, for any pair, is the paper case's definition (docs/explanation/statistics.md,
"Recontact"): the clearance falls to the threshold after it has first opened beyond it. The
minimum is refined between steps by the parabola through the three samples
around a sampled local minimum, so it does not move with where steps fall. A
clearance is never below zero: a reading <= 0 is contact (sepmj.sim.minima).
"""

from __future__ import annotations

import numpy as np

from sepmj.core.schema import Analysis
from sepmj.sim.nbody.results import PairResult


class PairWatch:
    """Running measurements of P pairs in N worlds.

    Args:
        sc: the vehicle scenario (its pairs); n: worlds; a: its analysis settings.
    """

    def __init__(self, sc, n: int, a: Analysis) -> None:
        self.pairs = sc.pairs
        p = len(self.pairs)
        self.safe = np.array([x.safe_distance_m or a.safe_distance_m for x in self.pairs])
        self.on_clearance = np.array([x.safe_measure == "clearance" for x in self.pairs], bool)
        self.thr = a.recontact_threshold_m
        self.times = np.asarray(a.times_after_release_s, dtype=float)
        self.n, self.p = n, p
        self.opened_t = np.full((n, p), np.inf)
        self.min_c = np.full((n, p), np.inf)
        self.min_t = np.zeros((n, p))
        self.first_c = None
        self.reach = np.full((n, p), np.inf)
        self.at_d = np.full((n, p, len(self.times)), np.nan)
        self.at_c = np.full((n, p, len(self.times)), np.nan)
        self.prev: list[tuple[float, np.ndarray, np.ndarray]] = []  # last two (t, d, c)
        self.last = None

    def update(self, t: float, d: np.ndarray, c: np.ndarray, live: np.ndarray) -> None:
        """Take the step's readings: d, c (N, P) m at run time t; live (N,) bool."""
        if self.p == 0:
            return
        d = np.where(live[:, None], d, np.nan)
        c = np.where(live[:, None], c, np.nan)
        if self.first_c is None:
            self.first_c = c.copy()
        opened = np.isfinite(self.opened_t)
        newly = ~opened & (c > self.thr)
        self.opened_t[newly] = t
        # the sampled minimum, once opened (a reading that opens does not count);
        # a reading <= 0 is contact, clearance 0 from where the line through the
        # last reading crosses zero (sepmj.sim.minima: overlap is not a clearance)
        cc = np.maximum(c, 0.0)
        tt = np.full(c.shape, float(t))
        if self.prev:
            tp, _, cp = self.prev[-1]
            cross = (c <= 0.0) & (cp > 0.0) & np.isfinite(cp)
            with np.errstate(divide="ignore", invalid="ignore"):
                tt[cross] = (tp + cp / (cp - c) * (t - tp))[cross]
        take = (opened | newly) & (cc < self.min_c)
        self.min_c[take], self.min_t[take] = cc[take], tt[take]
        if len(self.prev) == 2:
            (t0, _, c0), (t1, _, c1) = self.prev
            curv = c0 - 2 * c1 + c
            local = opened & np.isfinite(self.opened_t) & (c1 <= c0) & (c1 <= c) & (curv > 0)
            local &= self.opened_t < t0 + 0.5 * (t1 - t0)
            with np.errstate(divide="ignore", invalid="ignore"):
                shift = 0.5 * (c0 - c) / curv
                vertex = np.maximum(c1 - (c0 - c) ** 2 / (8 * curv), 0.0)
            better = local & (vertex < self.min_c)
            self.min_c[better] = vertex[better]
            self.min_t[better] = (t1 + shift * (t1 - t0))[better]
        s = np.where(self.on_clearance, c, d)  # what the safe distance applies to
        if self.prev:
            tp, dp, cp = self.prev[-1]
            dp = np.where(self.on_clearance, cp, dp)
            cross = ~np.isfinite(self.reach) & (dp < self.safe) & (s >= self.safe)
            with np.errstate(divide="ignore", invalid="ignore"):
                f = (self.safe - dp) / (s - dp)
            self.reach[cross] = (tp + f * (t - tp))[cross]
            d_prev = self.prev[-1][1]
            for i, ta in enumerate(self.times):
                if tp < ta <= t:
                    w = (ta - tp) / (t - tp)
                    self.at_d[:, :, i] = d_prev + w * (d - d_prev)
                    self.at_c[:, :, i] = cp + w * (c - cp)
        else:
            self.reach[s >= self.safe] = t
        self.prev = (self.prev + [(t, d, c)])[-2:]
        self.last = (d, c)

    def results(self) -> tuple[PairResult, ...]:
        """Each pair's outputs, once the run has ended."""
        out = []
        for k, p in enumerate(self.pairs):
            never = ~np.isfinite(self.opened_t[:, k])
            min_c = np.where(never, self.first_c[:, k], self.min_c[:, k])
            min_c = np.where(np.isfinite(min_c), min_c, self.last[1][:, k])
            out.append(
                PairResult(
                    name=p.name,
                    a=p.a,
                    b=p.b,
                    safe_distance_m=float(self.safe[k]),
                    safe_measure=p.safe_measure,
                    threshold_m=float(self.thr),
                    analysis_times_s=self.times,
                    d_rel_m=self.at_d[:, k],
                    clearance_at_m=self.at_c[:, k],
                    opened_time_s=self.opened_t[:, k],
                    min_clearance_m=min_c,
                    min_clearance_time_s=np.where(never, 0.0, self.min_t[:, k]),
                    recontact=~never & (min_c <= self.thr),
                    t_reach_safe_s=self.reach[:, k],
                    d_rel_end_m=self.last[0][:, k],
                    clearance_end_m=self.last[1][:, k],
                )
            )
        return tuple(out)
