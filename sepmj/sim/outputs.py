"""What a run measures, step by step: distances, clearances, the spring stroke, traces.

`Outputs` accumulates, per world, d_rel and the relative position at the
analysis times (interpolated between steps), the d_rel grid, the minimum
clearance (overall and after the spring stroke) and recontact, the stroke end,
and the separation-time Mach number and payload drag; and, when tracing, the
time series. It also decides where the clearance sensor must run
(`sensor_mask`).
"""

from __future__ import annotations

import numba
import numpy as np

from sepmj.core.schema import Scenario
from sepmj.physics import vec
from sepmj.sim import gates, minima
from sepmj.sim.events import Events
from sepmj.sim.kinematics import Kinematics
from sepmj.sim.model import Vehicle
from sepmj.sim.results import RunResult, Trace
from sepmj.sim.stepforces import OUT

# Trace series copied from the force pass's diagnostics: trace name -> column.
TRACE_FROM_FORCE_PASS = {
    "mach_booster": "mach_booster",
    "mach_payload": "mach_payload",
    "q_booster": "q_booster_pa",
    "q_payload": "q_payload_pa",
    "alpha_booster": "alpha_booster_rad",
    "alpha_payload": "alpha_payload_rad",
    "drag_booster": "axial_booster_n",
    "drag_payload": "axial_payload_n",
    "thrust": "thrust_n",
    "chute_drag": "chute_drag_n",
    "chute_cd_s": "chute_cd_s_m2",
    "mach_chute": "mach_chute",
    "q_chute": "q_chute_pa",
}


class Outputs:
    """The per-world measurements of a run of N worlds.

    Args:
        sc: the scenario; vehicle: its compiled vehicle.
        model_values: path -> (N,) values read back from the compiled models.
        dt: the timestep, s.
        spring_len0: (N,) spring tendon length at t = 0, m.
        nsteps: the run's last step (always traced).
        trace: keep time series.
        grid_interval_s: spacing of the d_rel grid, s.
    """

    def __init__(
        self,
        sc: Scenario,
        vehicle: Vehicle,
        model_values: dict[str, np.ndarray],
        dt: float,
        spring_len0: np.ndarray,
        nsteps: int,
        *,
        trace: bool,
        grid_interval_s: float,
    ) -> None:
        n = len(spring_len0)
        self.sc, self.v, self.dt = sc, vehicle, dt
        t_rel0 = sc.clamp.release_time_s
        self.t_rel0 = t_rel0
        self.times = np.asarray(sc.analysis.times_after_release_s) + t_rel0
        self.grid_t = np.arange(0.0, sc.analysis.end_after_release_s + 1e-9, grid_interval_s)
        self.grid_k = np.rint((self.grid_t + t_rel0) / dt).astype(np.int64)
        self.trace_every = max(1, int(round(sc.analysis.trace_interval_s / dt)))
        self.trace = Trace() if trace else None
        self.nsteps = nsteps
        self.L_free = model_values["spring.compression_m"] + (
            vehicle.spring_free_length_m - sc.spring.compression_m
        )
        self.k_spring = model_values["spring.stiffness_n_m"]
        self.k_riser = model_values["parachute.riser_stiffness_n_m"]
        self.L_riser = model_values["parachute.riser_length_m"]
        self.stroke_end = np.full(n, np.nan)
        self.prev_spring = spring_len0.copy()
        self.min_clear = np.full(n, np.inf)
        self.min_clear_t = np.full(n, np.nan)
        self.min_clear_after = np.full(n, np.inf)
        self.min_clear_after_t = np.full(n, np.nan)
        self.recontact = np.zeros(n, bool)
        # the clearance has opened beyond the threshold; the last two readings
        # (inf: not sensed); whether each minimum is the last reading (`minima`)
        self.opened = np.zeros(n, bool)
        self._c1 = np.full(n, np.inf)
        self._c2 = np.full(n, np.inf)
        self._mc_prev = np.zeros(n, bool)
        self._mca_prev = np.zeros(n, bool)
        self.mach_sep = np.full(n, np.nan)
        self.axial_sep = np.full(n, np.nan)
        self.d_at = np.full((n, len(self.times)), np.nan)
        self.rel_at = np.full((n, len(self.times), 3), np.nan)
        self.d_grid = np.full((n, len(self.grid_t)), np.nan)
        self.done_stroke = np.zeros(n, bool)
        self.prev_rel = np.full((n, 3), np.nan)
        # each analysis time's step k0 and weight w1: at k0 exactly when w1 is
        # 0, else interpolated between steps k0 and k0 + 1
        s = self.times / dt
        self._at_k0 = np.floor(s + 1e-9).astype(np.int64)
        self._at_w1 = s - self._at_k0
        self._grid_j = {}  # step -> the first d_rel grid column it fills
        for j, kg in enumerate(self.grid_k.tolist()):
            self._grid_j.setdefault(kg, j)
        self._per_world = None

    def sensor_mask(
        self, d_now: np.ndarray, r_sum: float, released: np.ndarray, failed: np.ndarray
    ) -> np.ndarray:
        """(N,) bool: the worlds whose clearance sensor must run this step.

        See `sepmj.sim.gates`: while clamped or in the spring stroke, when
        tracing, or where the bounding-sphere bound d - r_sum reaches the
        smallest clearance since the stroke. The engine takes the same gate
        fused with the collision gate (`gates.step_gates`).

        Args:
            d_now: (N,) CG-to-CG distance, m; r_sum: the stages' bounding radii, m.
        """
        on = np.empty(len(d_now), bool)
        gates.sensor_mask(
            np.ascontiguousarray(d_now, float), float(r_sum), released, failed,
            self.done_stroke, self.min_clear_after, self.trace is not None, on,
        )  # fmt: skip
        return on

    def record(
        self,
        k: int,
        t: float,
        kin: Kinematics,
        clearance_m: np.ndarray,
        ev: Events,
        diag: np.ndarray,
    ) -> None:
        """Measure step k (time t, s) after the events and loads of that step.

        Args:
            kin: the closed-form kinematics at t.
            clearance_m: (N,) sensed clearance, m (inf where the sensor is off).
            ev: the event state; diag: (N, len(OUT_COLUMNS)) the force pass's diagnostics.
        """
        v = self.v
        if self._per_world is None:  # the events' constants, as (N,) arrays, once
            shape = ev.released.shape
            self._per_world = tuple(
                np.ascontiguousarray(np.broadcast_to(a, shape), dtype=dt)
                for a, dt in ((ev.t_release_s, float), (ev.k_release, np.int64),
                              (self.L_free, float))
            )  # fmt: skip
        t_release, k_release, L_free = self._per_world
        _record(
            k, t, self.dt, kin.xpos, kin.ten_length, np.ascontiguousarray(clearance_m, float),
            ev.released, t_release, k_release,
            v.body["booster"], v.body["payload"], v.tendon["spring"],
            float(self.sc.analysis.recontact_threshold_m), L_free, diag,
            OUT["mach_payload"], OUT["axial_payload_n"], self._at_k0, self._at_w1,
            self._grid_j.get(k, -1),
            self.stroke_end, self.prev_spring, self.min_clear, self.min_clear_t,
            self.min_clear_after, self.recontact, self.done_stroke, self.mach_sep,
            self.axial_sep, self.d_at, self.rel_at, self.d_grid, self.prev_rel,
            self.opened, self._c1, self._c2, self._mc_prev, self._mca_prev,
            self.min_clear_after_t,
        )  # fmt: skip
        if self.trace is not None and (k % self.trace_every == 0 or k == self.nsteps):
            ib, ip = v.body["booster"], v.body["payload"]
            rel = kin.xpos[:, ip] - kin.xpos[:, ib]
            sl = kin.ten_length[:, v.tendon["spring"]]
            self._trace_row(t, kin, vec.norm(rel), rel, clearance_m, sl, ev, diag)

    def _trace_row(self, t, kin, d, rel, clear, sl, ev: Events, diag) -> None:
        v = self.v
        ib, ip, ic = (v.body[k] for k in ("booster", "payload", "chute"))
        trz = v.tendon["riser"]
        L_free, L_riser = self.L_free, self.L_riser
        spring_f = np.where(sl < L_free, self.k_spring * (L_free - sl), 0.0)
        riser_len = kin.ten_length[:, trz]
        taut = riser_len > L_riser
        f_damp = diag[:, OUT["riser_damping_force_n"]]
        riser_t = np.where(taut, self.k_riser * (riser_len - L_riser) + f_damp, 0.0)
        self.trace.add(
            t - self.t_rel0,
            booster_pos=kin.xpos[:, ib],
            booster_quat=kin.xquat[:, ib],
            payload_pos=kin.xpos[:, ip],
            payload_quat=kin.xquat[:, ip],
            chute_pos=kin.xpos[:, ic],
            riser_attach=kin.site_xpos[:, v.site["payload_riser_attach"]],
            **{
                f"{b}_vel": diag[:, OUT[f"vel_{b}_x"] : OUT[f"vel_{b}_z"] + 1]
                for b in ("booster", "payload", "chute")
            },
            **{name: diag[:, OUT[col]] for name, col in TRACE_FROM_FORCE_PASS.items()},
            **{
                f"{b}_rates": diag[:, OUT[f"rate_{b}_p"] : OUT[f"rate_{b}_r"] + 1]
                for b in ("booster", "payload")
            },
            payload_origin_vel=diag[
                :, OUT["vel_payload_origin_x"] : OUT["vel_payload_origin_z"] + 1
            ],
            d_rel=d,
            rel_pos=rel,
            clearance=clear,
            spring_force=spring_f,
            riser_tension=riser_t,
            phase=diag[:, OUT["phase"]].astype(np.int64),
            released=ev.released,
            ejected=ev.ejected,
        )

    def result(
        self,
        ev: Events,
        failed: np.ndarray,
        fail_reason: list,
        fail_time_s: np.ndarray,
        model_values: dict[str, np.ndarray],
        sensor_world_steps: int,
    ) -> RunResult:
        """The run's outputs; failed worlds' measurements are NaN."""
        # one definition: recontact is the reported minimum at the threshold
        with np.errstate(invalid="ignore"):
            self.recontact[:] = self.min_clear <= self.sc.analysis.recontact_threshold_m
        for arr in (self.d_at, self.d_grid, self.min_clear, self.min_clear_after, self.stroke_end,
                    self.min_clear_after_t):  # fmt: skip
            arr[failed] = np.nan
        self.rel_at[failed] = np.nan
        return RunResult(
            analysis_times_s=np.asarray(self.sc.analysis.times_after_release_s),
            d_rel_m=self.d_at,
            rel_pos_m=self.rel_at,
            min_clearance_m=self.min_clear,
            min_clearance_time_s=self.min_clear_t,
            min_clearance_after_stroke_m=self.min_clear_after,
            min_clearance_after_stroke_time_s=self.min_clear_after_t,
            recontact=self.recontact,
            stroke_end_s=self.stroke_end,
            line_stretch_s=ev.t_ls - ev.t_release_s,
            mach_at_sep=self.mach_sep,
            payload_axial_n_at_sep=self.axial_sep,
            grid_t_s=self.grid_t,
            d_rel_grid_m=self.d_grid,
            failed=failed,
            fail_reason=fail_reason,
            fail_time_s=fail_time_s,
            model_values=model_values,
            sensor_world_steps=sensor_world_steps,
            trace=self.trace,
        )


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _record(
    k, t, dt, xpos, ten, clear, released, t_release, k_release, ib, ip, ts, threshold,
    L_free, diag, col_mach, col_axial, at_k0, at_w1, j_grid,
    stroke_end, prev_spring, min_clear, min_clear_t, min_clear_after, recontact,
    done_stroke, mach_sep, axial_sep, d_at, rel_at, d_grid, prev_rel,
    opened, c1, c2, mc_prev, mca_prev, min_clear_after_t,
):  # fmt: skip
    """`Outputs.record`'s measurements, world by world, in place (same formulas and
    operation order as the numpy expressions they replace)."""
    for w in range(xpos.shape[0]):
        r0 = xpos[w, ip, 0] - xpos[w, ib, 0]
        r1 = xpos[w, ip, 1] - xpos[w, ib, 1]
        r2 = xpos[w, ip, 2] - xpos[w, ib, 2]
        d = np.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
        c = clear[w]
        tr_rel = t - t_release[w]
        # recontact (docs/explanation/statistics.md, "Recontact"): the clearance falls to
        # the threshold after it has first opened beyond it; min_clear is the smallest since
        # then, from the release instant on (before opening: since release)
        if released[w] and tr_rel > -1e-12:
            if not opened[w] and threshold < c < np.inf:
                opened[w] = True
                min_clear[w] = c
                min_clear_t[w] = tr_rel
                mc_prev[w] = True
            else:
                min_clear[w], min_clear_t[w], mc_prev[w] = minima.update(
                    min_clear[w], min_clear_t[w], mc_prev[w], c, c1[w], c2[w], tr_rel, dt, False
                )
        sl = ten[w, ts]
        prev = prev_spring[w]
        if released[w] and stroke_end[w] != stroke_end[w] and sl >= L_free[w]:
            frac = (L_free[w] - prev) / (sl - prev if sl > prev else 1.0)
            if frac < 0.0:
                frac = 0.0
            elif frac > 1.0:
                frac = 1.0
            stroke_end[w] = (k - 1 + frac) * dt - t_release[w]
            # the clearance at the stroke's end, between this step and the last
            # (both sensed: the sensor runs through the stroke)
            ce = c1[w] + frac * (c - c1[w]) if c < np.inf and c1[w] < np.inf else c
            min_clear_after[w] = max(ce, 0.0) if ce == ce else ce  # contact: 0 (minima)
            min_clear_after_t[w] = stroke_end[w]
            mca_prev[w] = False
        prev_spring[w] = sl
        done = stroke_end[w] == stroke_end[w]
        done_stroke[w] = done
        if done:  # a NaN reading makes it NaN, as np.minimum did
            min_clear_after[w], min_clear_after_t[w], mca_prev[w] = minima.update(
                min_clear_after[w], min_clear_after_t[w], mca_prev[w], c, c1[w], c2[w],
                tr_rel, dt, True,
            )  # fmt: skip
        c2[w] = c1[w]
        c1[w] = c
        if k == k_release[w]:
            mach_sep[w] = diag[w, col_mach]
            axial_sep[w] = diag[w, col_axial]
        for j in range(at_k0.shape[0]):
            w1 = at_w1[j]
            if k == at_k0[j] and w1 < 1e-9:
                d_at[w, j] = d
                rel_at[w, j, 0], rel_at[w, j, 1], rel_at[w, j, 2] = r0, r1, r2
            elif k == at_k0[j] + 1 and k > 0:
                i0 = (1 - w1) * prev_rel[w, 0] + w1 * r0
                i1 = (1 - w1) * prev_rel[w, 1] + w1 * r1
                i2 = (1 - w1) * prev_rel[w, 2] + w1 * r2
                rel_at[w, j, 0], rel_at[w, j, 1], rel_at[w, j, 2] = i0, i1, i2
                d_at[w, j] = np.sqrt(i0 * i0 + i1 * i1 + i2 * i2)
        if j_grid >= 0:
            d_grid[w, j_grid] = d
        prev_rel[w, 0], prev_rel[w, 1], prev_rel[w, 2] = r0, r1, r2
