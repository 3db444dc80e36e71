"""Each listed pair's measurements, step by step: d_rel, clearance and their events.

A pair opens once no mechanism joins its two bodies (`joined_pairs`: no weld,
engaged joint or parachute stowage pin links them, directly or through a chain
of bodies still joined) and its clearance exceeds the recontact threshold; its
`opened_time_s` is that step's time. Recontact, for any pair, is the paper
case's definition (docs/explanation/statistics.md, "Recontact"): the clearance
falls to the threshold after the pair has opened. The minimum is taken from the
opening on, refined between steps by the parabola through the three samples
around a sampled local minimum, so it does not move with where steps fall. A
clearance is never below zero: a reading <= 0 is contact (sepmj.sim.minima).

The analysis times and clearance windows are on the run's clock, or, with
`analysis.times_relative_to = "open"`, after each pair's own opening (per world):
a pair that never opened reads nan there, and one that opened too late for the
run to reach them is an error (`PairWatch.check_reached`).

At the analysis times a pair also reads its bodies' relative attitude angle
(deg: between their body x axes, atan2(|a x b|, a . b), in [0, 180]) and
relative rate (deg/s: |omega_b - omega_a|, world frame), interpolated between
the two steps around the time as d_rel is (`PairAttitude`; read only at those
steps). Each pair's safe distance is per world (`safe_distances`: a dispersed
one is the sample's own), and d_rel's first-reach time of each
`analysis.reach_distances_m` is kept beside the safe distance's, on the run's
clock, interpolated between steps.
"""

from __future__ import annotations

import numpy as np

from sepmj.core.errors import SepmjError
from sepmj.core.schema import Analysis
from sepmj.sim.nbody.results import PairResult


def joined_pairs(
    eq_active: np.ndarray, links: np.ndarray, pairs: np.ndarray, nb: int
) -> np.ndarray:
    """Whether each pair's two bodies are joined by the active mechanisms.

    Args:
        eq_active: (N, E) bool, each equality constraint on in each world.
        links: (E, 2) int, the two body indices (0..nb-1) each constraint joins.
        pairs: (P, 2) int, each pair's two body indices.
        nb: number of bodies.

    Returns:
        (N, P) bool: the two bodies lie in one connected component of the graph
        whose edges are the active constraints.
    """
    n = eq_active.shape[0]
    r = np.zeros((n, nb, nb), bool)
    r[:, np.arange(nb), np.arange(nb)] = True
    for e, (i, j) in enumerate(links):
        on = np.asarray(eq_active[:, e], bool)
        r[on, i, j] = r[on, j, i] = True
    for _ in range(max(1, int(np.ceil(np.log2(max(nb, 2)))))):  # transitive closure
        r = np.matmul(r.astype(np.int32), r.astype(np.int32)) > 0
    return r[:, pairs[:, 0], pairs[:, 1]] if len(pairs) else np.zeros((n, 0), bool)


def safe_distances(sc, value, overrides) -> np.ndarray:
    """(N, P) m: each pair's safe distance in each world: the pair's own
    `pairs.A-B.safe_distance_m` where it states one (> 0) or it is varied per
    world (an override: a dispersion), else `analysis.safe_distance_m`, each
    read per world by value(path) -> (N,)."""
    cols = [
        value(f"pairs.{p.name}.safe_distance_m")
        if p.safe_distance_m > 0 or f"pairs.{p.name}.safe_distance_m" in overrides
        else value("analysis.safe_distance_m")
        for p in sc.pairs
    ]
    return np.stack(cols, 1) if cols else np.zeros((len(value("analysis.safe_distance_m")), 0))


class PairAttitude:
    """Each pair's relative attitude angle and rate, from MuJoCo's state.

    Args:
        sc: the vehicle scenario; compiled: its `build.Compiled` (body ids and
            qvel addresses). A 3-dof body does not rotate: rate 0.
    """

    def __init__(self, sc, compiled) -> None:
        dof = {b.name: b.dof for b in sc.bodies}
        ab = [(p.a, p.b) for p in sc.pairs]
        self.ids = np.array([[compiled.body[x] for x in q] for q in ab], int).reshape(-1, 2)
        self.adr = np.array([[compiled.qvel_adr[x] for x in q] for q in ab], int).reshape(-1, 2)
        self.rot = np.array([[dof[x] == 6 for x in q] for q in ab], bool).reshape(-1, 2)

    def __call__(self, xmat: np.ndarray, qvel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(angle deg, rate deg/s), each (N, P), from xmat (N, nbody, 9) and qvel (N, nv)."""
        n = len(qvel)
        r = np.asarray(xmat).reshape(n, -1, 3, 3)
        ra, rb = r[:, self.ids[:, 0]], r[:, self.ids[:, 1]]  # (N, P, 3, 3) body to world
        xa, xb = ra[..., 0], rb[..., 0]  # the body x axes, world frame
        ang = np.arctan2(np.linalg.norm(np.cross(xa, xb), axis=-1), np.sum(xa * xb, axis=-1))
        w = []
        for side, rs in ((0, ra), (1, rb)):
            loc = np.zeros((n, len(self.ids), 3))
            for k in np.nonzero(self.rot[:, side])[0]:  # a free joint's rates, body axes
                loc[:, k] = qvel[:, self.adr[k, side] + 3 : self.adr[k, side] + 6]
            w.append(np.einsum("npij,npj->npi", rs, loc))  # to the world frame
        return np.degrees(ang), np.degrees(np.linalg.norm(w[1] - w[0], axis=-1))


def mechanism_links(sc, compiled) -> np.ndarray:
    """(E, 2) the two bodies (indices in sc's body order) each equality
    constraint of the compiled vehicle joins, in the model's equality order: a
    weld, a joint's pins, a parachute's stowage pin."""
    m = compiled.model
    idx = {compiled.body[b]: k for k, b in enumerate(sc.body_names)}
    pairs = [(idx[int(m.eq_obj1id[e])], idx[int(m.eq_obj2id[e])]) for e in range(m.neq)]
    return np.array(pairs, int).reshape(-1, 2)


class PairWatch:
    """Running measurements of P pairs in N worlds.

    Args:
        sc: the vehicle scenario (its pairs); n: worlds; a: its analysis settings.
        links: (E, 2) body indices (the scenario's body order) each equality
            constraint of the model joins, in the model's equality order; None:
            no mechanism joins any pair.
        safe: (N, P) m, each pair's safe distance per world (`safe_distances`);
            None: the scenario's, the same in every world.
        dt: the step, s: the attitude is read at the steps within dt of an
            analysis time (0: at every step it is given).
    """

    def __init__(
        self,
        sc,
        n: int,
        a: Analysis,
        links: np.ndarray | None = None,
        *,
        safe: np.ndarray | None = None,
        dt: float = 0.0,
    ) -> None:
        self.pairs = sc.pairs
        p = len(self.pairs)
        idx = {b: k for k, b in enumerate(sc.body_names)}
        self.pair_idx = np.array([(idx[x.a], idx[x.b]) for x in self.pairs], int).reshape(-1, 2)
        self.nb = len(sc.body_names)
        self.links = np.zeros((0, 2), int) if links is None else np.asarray(links, int)
        self.joined = np.zeros((n, p), bool)
        self._eq_seen = None
        nominal = [x.safe_distance_m or a.safe_distance_m for x in self.pairs]
        self.safe = np.broadcast_to(
            np.asarray(nominal if safe is None else safe, float), (n, p)
        ).copy()
        self.dt = float(dt)
        self.reach_at = np.asarray(a.reach_distances_m, dtype=float)
        self.t_reach = np.full((n, p, len(self.reach_at)), np.inf)
        self.at_ang = np.full((n, p, len(a.times_after_release_s)), np.nan)
        self.at_rate = np.full((n, p, len(a.times_after_release_s)), np.nan)
        self.prev_att = None  # (angle, rate) at the last step, if read there
        self.on_clearance = np.array([x.safe_measure == "clearance" for x in self.pairs], bool)
        self.thr = a.recontact_threshold_m
        self.relative = getattr(a, "times_relative_to", "run") == "open"
        self.times = np.asarray(a.times_after_release_s, dtype=float)
        self.windows = np.asarray(a.clearance_windows_s, dtype=float).reshape(-1, 2)
        self.n, self.p = n, p
        self.opened_t = np.full((n, p), np.inf)
        self.min_c = np.full((n, p), np.inf)
        self.min_t = np.zeros((n, p))
        self.first_c = None
        self.reach = np.full((n, p), np.inf)
        self.at_d = np.full((n, p, len(self.times)), np.nan)
        self.at_c = np.full((n, p, len(self.times)), np.nan)
        self.win_c = np.full((n, p, len(self.windows)), np.inf)
        self.win_t = np.full((n, p, len(self.windows)), np.nan)
        self.prev: list[tuple[float, np.ndarray, np.ndarray]] = []  # last two (t, d, c)
        self.last = None

    def _update_joined(self, eq_active: np.ndarray | None) -> None:
        if eq_active is None or not len(self.links):
            return
        if self._eq_seen is not None and np.array_equal(eq_active, self._eq_seen):
            return
        self._eq_seen = np.array(eq_active, bool, copy=True)
        self.joined = joined_pairs(self._eq_seen, self.links, self.pair_idx, self.nb)

    def _origin(self) -> np.ndarray:
        """(N, P) s: where the analysis clock of each pair starts."""
        return self.opened_t if self.relative else np.zeros((self.n, self.p))

    def update(
        self,
        t: float,
        d: np.ndarray,
        c: np.ndarray,
        live: np.ndarray,
        eq_active=None,
        attitude=None,
    ) -> None:
        """Take the step's readings: d, c (N, P) m at run time t; live (N,) bool;
        eq_active (N, E) bool, the mechanisms' constraints on for the step;
        attitude: a callable () -> (angle deg, rate deg/s), each (N, P) (a
        `PairAttitude` on the step's state), called only at the steps around an
        analysis time (None: no attitude is read)."""
        if self.p == 0:
            return
        self._update_joined(eq_active)
        d = np.where(live[:, None], d, np.nan)
        c = np.where(live[:, None], c, np.nan)
        if self.first_c is None:
            self.first_c = c.copy()
        opened = np.isfinite(self.opened_t)
        newly = ~opened & ~self.joined & (c > self.thr)
        self.opened_t[newly] = t
        # the sampled minimum, once opened (the opening reading included);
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
        att = None
        if attitude is not None and self._near_a_time(t):
            att = tuple(np.where(live[:, None], x, np.nan) for x in attitude())
        s = np.where(self.on_clearance, c, d)  # what the safe distance applies to
        if self.prev:
            tp, dp, cp = self.prev[-1]
            dp = np.where(self.on_clearance, cp, dp)
            cross = ~np.isfinite(self.reach) & (dp < self.safe) & (s >= self.safe)
            with np.errstate(divide="ignore", invalid="ignore"):
                f = (self.safe - dp) / (s - dp)
            self.reach[cross] = (tp + f * (t - tp))[cross]
            dp = self.prev[-1][1]
            if len(self.reach_at):  # d_rel's reach distances
                cross = (
                    np.isinf(self.t_reach)
                    & (dp[..., None] < self.reach_at)
                    & (d[..., None] >= self.reach_at)
                )
                with np.errstate(divide="ignore", invalid="ignore"):
                    f = (self.reach_at - dp[..., None]) / (d - dp)[..., None]
                self.t_reach[cross] = (tp + f * (t - tp))[cross]
            self._sample(tp, dp, cp, t, d, c, att)
        else:
            self.reach[s >= self.safe] = t
            self.t_reach[d[..., None] >= self.reach_at] = t
            self._window(t, c, None)
        self.prev = (self.prev + [(t, d, c)])[-2:]
        self.prev_att = att
        self.last = (d, c)

    def _near_a_time(self, t: float) -> bool:
        """Whether some world's analysis time lies within a step of t (this step
        or the next brackets it), so the attitude is read here."""
        if not len(self.times):
            return False
        if self.dt <= 0:
            return True
        if not self.relative:  # the same times in every world: a test of scalars
            return any(abs(x - t) <= 1.5 * self.dt for x in self.times.tolist())
        at = self.opened_t[..., None] + self.times
        with np.errstate(invalid="ignore"):
            return bool(np.any((at > t - 1.5 * self.dt) & (at <= t + 1.5 * self.dt)))

    def _sample(self, tp, dp, cp, t, d, c, att=None) -> None:
        """The analysis times and windows between the last reading (tp) and this
        (t); att: this step's (angle, rate) (N, P), if read."""
        o = self._origin()
        with np.errstate(invalid="ignore"):
            for i, ta in enumerate(self.times):
                at = o + ta
                hit = (tp < at) & (at <= t)
                if hit.any():
                    w = (at - tp) / (t - tp)
                    self.at_d[:, :, i] = np.where(hit, dp + w * (d - dp), self.at_d[:, :, i])
                    self.at_c[:, :, i] = np.where(hit, cp + w * (c - cp), self.at_c[:, :, i])
                    if att is not None:
                        prev_att = self.prev_att or (np.full(d.shape, np.nan),) * 2
                        for out, x0, x1 in zip(
                            (self.at_ang, self.at_rate), prev_att, att, strict=True
                        ):
                            v = np.where(w >= 1.0, x1, x0 + w * (x1 - x0))
                            out[:, :, i] = np.where(hit, v, out[:, :, i])
        self._window(t, c, (tp, cp))

    def _window(self, t, c, prev) -> None:
        """Each window's minimum of the piecewise-linear clearance (clamped at
        0): the readings inside it and the interpolated values at its edges."""
        if not len(self.windows):
            return
        o = self._origin()
        cc = np.maximum(c, 0.0)
        with np.errstate(invalid="ignore"):
            for j, (w0, w1) in enumerate(self.windows):
                a, b = o + w0, o + w1
                cand = [(np.where((a <= t) & (t <= b), cc, np.inf), np.full(c.shape, float(t)))]
                if prev is not None:
                    tp, cp = prev
                    for edge in (a, b):
                        inside = (tp < edge) & (edge < t)
                        v = np.maximum(cp + (edge - tp) / (t - tp) * (c - cp), 0.0)
                        cand.append((np.where(inside, v, np.inf), edge))
                for v, tv in cand:
                    better = np.isfinite(v) & (v < self.win_c[:, :, j])
                    self.win_c[:, :, j] = np.where(better, v, self.win_c[:, :, j])
                    self.win_t[:, :, j] = np.where(better, tv, self.win_t[:, :, j])

    def check_reached(self, end_s: float, live: np.ndarray) -> None:
        """SepmjError when, with times after the opening, a live world's pair
        opened too late for the run to reach one of its analysis times or
        windows: the run is too short for what the file asks (a pair that never
        opened has no such times: they read nan)."""
        if not self.relative or self.p == 0:
            return
        last = max([*self.times, *self.windows[:, 1]], default=0.0)
        late = live[:, None] & np.isfinite(self.opened_t) & (self.opened_t + last > end_s + 1e-9)
        if late.any():
            w, k = (int(x[0]) for x in np.nonzero(late))
            t_open = float(self.opened_t[w, k])
            raise SepmjError(
                f"pair {self.pairs[k].name} opened at +{t_open:.3f} s (world {w}): "
                f"{last:g} s after its opening (+{t_open + last:.3f} s) is past the run's end "
                f"(analysis.end_after_release_s = {end_s:g} s), so its analysis times or "
                '"clearance_windows_s" (times_relative_to = "open") cannot be read; '
                "lengthen the run or state earlier times"
            )

    def results(self) -> tuple[PairResult, ...]:
        """Each pair's outputs, once the run has ended."""
        out = []
        win_c = np.where(np.isfinite(self.win_c), self.win_c, np.nan)
        for k, p in enumerate(self.pairs):
            never = ~np.isfinite(self.opened_t[:, k])
            min_c = np.where(never, self.first_c[:, k], self.min_c[:, k])
            min_c = np.where(np.isfinite(min_c), min_c, self.last[1][:, k])
            out.append(
                PairResult(
                    name=p.name,
                    a=p.a,
                    b=p.b,
                    safe_distance_m=self.safe[:, k].copy(),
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
                    times_relative_to="open" if self.relative else "run",
                    clearance_windows_s=self.windows,
                    min_clearance_window_m=win_c[:, k],
                    min_clearance_window_time_s=self.win_t[:, k],
                    rel_angle_deg=self.at_ang[:, k],
                    rel_rate_deg_s=self.at_rate[:, k],
                    reach_distances_m=self.reach_at,
                    t_reach_s=self.t_reach[:, k],
                )
            )
        return tuple(out)
