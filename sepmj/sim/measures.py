"""The review quantities a run measures besides d_rel: clearance at the analysis
times, the minimum clearance over declared windows, the stages' relative attitude
and rate at the analysis times, and the time d_rel first reaches a distance.

* **Clearance at an analysis time** (m): the surface-to-surface distance of
  MuJoCo's collision geometry, interpolated linearly between the two steps that
  bracket the time, as d_rel is. The clearance sensor is forced on at those
  steps, with its cutoff raised above an upper bound of the clearance
  (d + r_sum + slack), so the reading is exact however far apart the stages are.
* **Minimum clearance over a window** [t0, t1] (m, and when): the smallest
  sensed clearance at the steps inside the window, refined between steps
  (`sepmj.sim.minima`). The sensor runs in a window
  wherever the lower bound d - r_sum reaches the window's smallest reading so
  far (and at its first step), with the exact cutoff, so the minimum is the
  minimum over every step of the window, not over the gated ones.
* **Relative attitude angle** (deg): the angle between the two stages' body x
  axes, atan2(|a x b|, a . b), in [0, 180]. **Relative angular rate** (deg/s):
  |omega_payload - omega_booster| in the world frame, from the velocities at t
  the force pass uses (the leapfrog mid-step reading). Both interpolated
  between the bracketing steps.
* **Time to reach a distance** D (s after release): the first time d_rel >= D
  after release, interpolated linearly between steps; +inf if never within the
  run. The per-world (dispersed) safe distance is always measured, as column 0,
  then `analysis.reach_distances_m`.

Nothing here feeds back into the dynamics: the sensor and its cutoff change
only what is read, not a bit of the state.
"""

from __future__ import annotations

import numba
import numpy as np

from sepmj.sim import minima

# An upper bound of the clearance: any two points of the stages are within
# d + r_sum of each other (r_sum bounds the geometry about the CGs); the slack
# keeps MuJoCo's distance query well inside its cutoff.
EXACT_CUTOFF_SLACK_M = 1.0


def for_run(sc, p, n: int, dt: float) -> Measures:
    """The run's `Measures`: analysis times, clearance windows, and the reach
    distances (the per-world safe distance first, then
    `analysis.reach_distances_m`), from the scenario sc and its batched copy p
    (`setup.batched_scenario`)."""
    a = sc.analysis
    reach = np.column_stack(
        [np.broadcast_to(p.analysis.safe_distance_m, (n,))]
        + [np.full(n, float(r)) for r in a.reach_distances_m]
    )
    return Measures(
        n, dt, p.clamp.release_time_s, a.times_after_release_s, a.clearance_windows_s, reach
    )


class Measures:
    """The per-world review quantities of a run of N worlds.

    Args:
        n: worlds; dt: the step, s; t_release_s: (N,) release time, s.
        times_s: (A,) analysis times after release, s.
        windows_s: (W, 2) clearance windows after release, s.
        reach_m: (N, R) distances whose first-reach time is measured, m.
    """

    def __init__(self, n, dt, t_release_s, times_s, windows_s, reach_m) -> None:
        self.dt = float(dt)
        self.t_release = np.ascontiguousarray(np.broadcast_to(t_release_s, (n,)), dtype=float)
        s = (np.asarray(times_s, float) + self.t_release[0]) / dt
        self.at_k0 = np.floor(s + 1e-9).astype(np.int64)
        self.at_w1 = s - self.at_k0
        # each window's span (absolute s) and the steps that bracket it: the
        # step at or before t0 and the step at or after t1
        self.win_t = np.ascontiguousarray(
            np.asarray(windows_s, float).reshape(-1, 2) + self.t_release[0]
        )
        self.win_k = np.column_stack(
            [np.floor(self.win_t[:, 0] / dt + 1e-9), np.ceil(self.win_t[:, 1] / dt - 1e-9)]
        ).astype(np.int64)
        self.reach = np.ascontiguousarray(reach_m, dtype=float)
        # the steps that bracket each analysis time, and each window's steps
        self._at_steps = {
            k for k0, w1 in zip(self.at_k0.tolist(), self.at_w1.tolist(), strict=True)
            for k in ((k0, k0 + 1) if w1 >= 1e-9 else (k0,))
        }  # fmt: skip
        self._win_steps = [tuple(w) for w in self.win_k.tolist()]
        na, nw, nr = len(self.at_k0), len(self.win_k), self.reach.shape[1]
        self.clear_at = np.full((n, na), np.nan)
        self.angle_at = np.full((n, na), np.nan)
        self.rate_at = np.full((n, na), np.nan)
        self.win_min = np.full((n, nw), np.inf)
        self.win_min_t = np.full((n, nw), np.nan)
        self.t_reach = np.full((n, nr), np.inf)
        # the clearance at the last step; the angle and rate at the last step that
        # brackets an analysis time (the only steps that take them)
        self.prev = np.full((n, 3), np.nan)
        self.prev_d = np.full(n, np.nan)
        self.prev2 = np.full(n, np.inf)  # the clearance two steps before (inf: not sensed)
        self.win_prev = np.zeros((n, nw), bool)  # each window's minimum is the last reading
        self.rate_now = np.zeros(n)  # rad/s, set by `rates` each step

    def needs_sensor(self, k: int) -> bool:
        """Whether step k may need forced clearance readings (cheap, exact test)."""
        return k in self._at_steps or any(a <= k <= b for a, b in self._win_steps)

    def force_sensor(self, k, xpos, ib, ip, r_sum_m, failed, sensor_on, cutoff_m) -> int:
        """Force the clearance sensor on where step k needs an exact reading.

        ORs those live worlds into sensor_on (N,) in place and raises their
        cutoff_m (N,) to at least d + r_sum + EXACT_CUTOFF_SLACK_M.

        Args:
            xpos: (N, nbody, 3) body origins (the CGs), m; ib, ip: stage ids.
            r_sum_m: the stages' bounding radii, m.

        Returns:
            The number of worlds forced.
        """
        return _forced(k, self.at_k0, self.at_w1, self.win_k, xpos, ib, ip, r_sum_m, failed,
                       self.win_min, EXACT_CUTOFF_SLACK_M, sensor_on, cutoff_m)  # fmt: skip

    def rates(self, k, xmat, qv, ib, ip, dof_b, dof_p) -> None:
        """Take the relative angular rate of step k from the velocities at its time t,
        before the step (after it, the engine's qv already holds the next step's).
        Only at the steps that bracket an analysis time, the only ones that read it.

        Args:
            k: the step.
            xmat: (N, nbody, 9) rotation matrices at t; qv: (N, nv) velocities at
                t (angular in body axes, rad/s); ib, ip: the stages' body ids;
                dof_b, dof_p: their first dofs.
        """
        if k in self._at_steps:
            _rates(xmat, np.ascontiguousarray(qv), ib, ip, dof_b, dof_p, self.rate_now)

    def record(self, k, t, xpos, xmat, ib, ip, clear_m, released) -> None:
        """Measure step k (time t, s), after its step (whose sensor read its start).

        Args:
            xpos: (N, nbody, 3) body origins (the CGs), m; xmat: (N, nbody, 9)
                rotation matrices, at t; ib, ip: booster and payload body ids.
            clear_m: (N,) sensed clearance (inf where off), m; released: (N,) bool.
        """
        _measure(
            k, k in self._at_steps, t, self.dt, xpos, xmat, self.rate_now, ib, ip,
            np.ascontiguousarray(clear_m, float), released, self.t_release, self.at_k0,
            self.at_w1, self.win_k, self.reach, self.clear_at, self.angle_at, self.rate_at,
            self.win_min, self.win_min_t, self.t_reach, self.prev, self.prev_d, self.prev2,
            self.win_prev, self.win_t,
        )  # fmt: skip

    def results(self, failed: np.ndarray) -> dict[str, np.ndarray]:
        """The RunResult fields; NaN in failed worlds (inf minima never sensed: NaN)."""
        win = np.where(np.isfinite(self.win_min), self.win_min, np.nan)
        out = {
            "clearance_at_m": self.clear_at,
            "rel_angle_deg": self.angle_at,
            "rel_rate_deg_s": self.rate_at,
            "min_clearance_window_m": win,
            "min_clearance_window_time_s": self.win_min_t,
            "t_reach_s": self.t_reach,
        }
        for a in out.values():
            a[failed] = np.nan
        return out


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _forced(k, at_k0, at_w1, win_k, xpos, ib, ip, r_sum, failed, win_min, slack, on, cutoff):
    n = 0
    for w in range(xpos.shape[0]):
        if failed[w]:
            continue
        r0 = xpos[w, ip, 0] - xpos[w, ib, 0]
        r1 = xpos[w, ip, 1] - xpos[w, ib, 1]
        r2 = xpos[w, ip, 2] - xpos[w, ib, 2]
        d = np.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
        f = False
        for j in range(at_k0.shape[0]):
            if k == at_k0[j] or (k == at_k0[j] + 1 and at_w1[j] >= 1e-9):
                f = True
        for j in range(win_k.shape[0]):
            ks, ke = win_k[j, 0], win_k[j, 1]
            edge = k == ks or k == ks + 1 or k == ke - 1 or k == ke
            if ks <= k <= ke and (edge or d - r_sum <= win_min[w, j]):
                f = True
        if f:
            on[w] = True
            cutoff[w] = max(cutoff[w], d + r_sum + slack)
            n += 1
    return n


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _rates(xmat, qv, ib, ip, db, dp, out):
    """|omega_payload - omega_booster| (N,), rad/s, world frame, from qv (N, nv)."""
    for w in range(qv.shape[0]):
        s = 0.0
        for i in range(3):
            ob = 0.0
            op = 0.0
            for j in range(3):
                ob += xmat[w, ib, 3 * i + j] * qv[w, db + 3 + j]
                op += xmat[w, ip, 3 * i + j] * qv[w, dp + 3 + j]
            s += (op - ob) * (op - ob)
        out[w] = np.sqrt(s)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _measure(
    k, at_step, t, dt, xpos, xmat, rate_now, ib, ip, clear, released, t_release, at_k0, at_w1,
    win_k, reach, clear_at, angle_at, rate_at, win_min, win_min_t, t_reach, prev, prev_d, prev2,
    win_prev, win_t,
):  # fmt: skip
    """`Measures.record`, world by world, in place. The angle and rate are taken
    only at_step (a step that brackets an analysis time): the interpolation reads
    them there and nowhere else (prev's angle and rate columns hold the last such
    step's)."""
    rad2deg = 180.0 / np.pi
    for w in range(xpos.shape[0]):
        r0 = xpos[w, ip, 0] - xpos[w, ib, 0]
        r1 = xpos[w, ip, 1] - xpos[w, ib, 1]
        r2 = xpos[w, ip, 2] - xpos[w, ib, 2]
        d = np.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
        if at_step:
            # the stages' x axes (first columns of R) and world angular velocities
            a0, a1, a2 = xmat[w, ib, 0], xmat[w, ib, 3], xmat[w, ib, 6]
            b0, b1, b2 = xmat[w, ip, 0], xmat[w, ip, 3], xmat[w, ip, 6]
            c0, c1, c2 = a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0
            ang = np.arctan2(np.sqrt(c0 * c0 + c1 * c1 + c2 * c2), a0 * b0 + a1 * b1 + a2 * b2)
            now = (clear[w], ang * rad2deg, rate_now[w] * rad2deg)
            for j in range(at_k0.shape[0]):
                w1 = at_w1[j]
                if k == at_k0[j] and w1 < 1e-9:
                    clear_at[w, j], angle_at[w, j], rate_at[w, j] = now[0], now[1], now[2]
                elif k == at_k0[j] + 1 and w1 >= 1e-9:
                    clear_at[w, j] = (1 - w1) * prev[w, 0] + w1 * now[0]
                    angle_at[w, j] = (1 - w1) * prev[w, 1] + w1 * now[1]
                    rate_at[w, j] = (1 - w1) * prev[w, 2] + w1 * now[2]
            prev[w, 1], prev[w, 2] = now[1], now[2]
        c = clear[w]
        c1, c2 = prev[w, 0], prev2[w]
        tr = t - t_release[w]
        for j in range(win_k.shape[0]):
            if c != c or not win_k[j, 0] <= k <= win_k[j, 1]:
                continue
            t0, t1 = win_t[j, 0], win_t[j, 1]
            lo, hi = t0 - t_release[w], t1 - t_release[w]
            m, mt, ap = win_min[w, j], win_min_t[w, j], win_prev[w, j]
            if k == win_k[j, 0] + 1 and t - dt < t0 - 1e-9 and c1 < np.inf and c < np.inf:
                # the window's start between the steps: the clearance there
                ce = c1 + (t0 - (t - dt)) / dt * (c - c1)
                m, mt, ap = minima.take(m, mt, ap, max(ce, 0.0), lo, False)
            if t0 - 1e-9 <= t <= t1 + 1e-9:
                if c <= 0.0:  # contact: clearance 0 (sepmj.sim.minima)
                    m, mt, ap = minima.touch(m, mt, ap, c, c1, tr, dt, lo)
                else:
                    m, mt, ap = minima.refine(m, mt, ap, c, c1, c2, tr - dt, dt, lo, hi)
                    m, mt, ap = minima.take(m, mt, ap, c, tr, True)
            elif t > t1 and k == win_k[j, 1]:
                # the step after the window: the right neighbour of its last
                # reading, and the clearance at its end between the steps
                m, mt, ap = minima.refine(m, mt, ap, c, c1, c2, tr - dt, dt, lo, hi)
                if c1 < np.inf and c < np.inf:
                    ce = c1 + (t1 - (t - dt)) / dt * (c - c1)
                    m, mt, ap = minima.take(m, mt, ap, max(ce, 0.0), hi, False)
            win_min[w, j], win_min_t[w, j], win_prev[w, j] = m, mt, ap
        if released[w] and t > t_release[w]:
            pd = prev_d[w]
            for j in range(reach.shape[1]):
                if t_reach[w, j] == np.inf and d >= reach[w, j]:
                    frac = 0.0
                    if pd == pd and d > pd and pd < reach[w, j]:
                        frac = (reach[w, j] - pd) / (d - pd)
                    t_reach[w, j] = (k - 1 + frac) * dt - t_release[w]
        prev2[w] = prev[w, 0]
        prev[w, 0] = c
        prev_d[w] = d
