"""What a run measures, step by step: distances, clearances, the spring stroke, traces.

`Outputs` accumulates, per world, d_rel and the relative position at the
analysis times (interpolated between steps), the d_rel grid, the minimum
clearance (overall and after the spring stroke) and recontact, the stroke end,
and the separation-time Mach number and payload drag; and, when tracing, the
time series. It also decides where the clearance sensor must run
(`sensor_mask`).
"""

from __future__ import annotations

import math

import numpy as np

from sepmj.core.schema import Scenario
from sepmj.physics import vec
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
        self.recontact = np.zeros(n, bool)
        self.mach_sep = np.full(n, np.nan)
        self.axial_sep = np.full(n, np.nan)
        self.d_at = np.full((n, len(self.times)), np.nan)
        self.rel_at = np.full((n, len(self.times), 3), np.nan)
        self.d_grid = np.full((n, len(self.grid_t)), np.nan)
        self.done_stroke = np.zeros(n, bool)
        self.prev_rel = None

    def sensor_mask(
        self, d_now: np.ndarray, r_sum: float, released: np.ndarray, failed: np.ndarray
    ) -> np.ndarray:
        """(N,) bool: the worlds whose clearance sensor must run this step.

        The sensor (a convex distance per geom pair, the dearest part of a
        step) runs only where it can matter: while clamped or in the spring
        stroke, when tracing, or where the bounding-sphere bound d - r_sum
        reaches the smallest clearance since the stroke. Elsewhere the true
        clearance provably exceeds that minimum, so both minima and the
        recontact flag stay exact.

        Args:
            d_now: (N,) CG-to-CG distance, m; r_sum: the stages' bounding radii, m.
        """
        if self.trace is not None:
            return ~failed
        ref = np.where(self.done_stroke, self.min_clear_after, np.inf)
        return ~failed & (~released | (d_now - r_sum <= ref))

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
        sc, v, dt = self.sc, self.v, self.dt
        ib, ip = v.body["booster"], v.body["payload"]
        ts = v.tendon["spring"]
        xpos, ten_len = kin.xpos, kin.ten_length
        released, t_release = ev.released, ev.t_release_s
        rel = xpos[:, ip] - xpos[:, ib]
        d = vec.norm(rel)
        clear = clearance_m
        tr_rel = t - t_release
        after = released & (tr_rel > 0)
        better = after & (clear < self.min_clear)
        self.min_clear = np.where(better, clear, self.min_clear)
        self.min_clear_t = np.where(better, tr_rel, self.min_clear_t)
        self.recontact |= after & (clear <= sc.analysis.recontact_threshold_m)
        sl = ten_len[:, ts]
        L_free, prev_spring = self.L_free, self.prev_spring
        crossed = released & np.isnan(self.stroke_end) & (sl >= L_free)
        if crossed.any():
            frac = (L_free - prev_spring) / np.where(sl > prev_spring, sl - prev_spring, 1.0)
            self.stroke_end = np.where(
                crossed, (k - 1 + np.clip(frac, 0.0, 1.0)) * dt - t_release, self.stroke_end
            )
        self.prev_spring = sl.copy()
        self.done_stroke = ~np.isnan(self.stroke_end)
        self.min_clear_after = np.where(
            self.done_stroke, np.minimum(self.min_clear_after, clear), self.min_clear_after
        )
        at_sep = k == ev.k_release
        if at_sep.any():
            self.mach_sep = np.where(at_sep, diag[:, OUT["mach_payload"]], self.mach_sep)
            self.axial_sep = np.where(at_sep, diag[:, OUT["axial_payload_n"]], self.axial_sep)
        for j, ta in enumerate(self.times):
            s = ta / dt
            k0 = int(math.floor(s + 1e-9))
            w1 = s - k0
            if k == k0 and w1 < 1e-9:
                self.d_at[:, j], self.rel_at[:, j] = d, rel
            elif k == k0 + 1 and self.prev_rel is not None:
                r = (1 - w1) * self.prev_rel + w1 * rel
                self.rel_at[:, j] = r
                self.d_at[:, j] = np.linalg.norm(r, axis=1)
        hit = np.nonzero(self.grid_k == k)[0]
        if hit.size:
            self.d_grid[:, hit[0]] = d
        self.prev_rel = rel
        if self.trace is not None and (k % self.trace_every == 0 or k == self.nsteps):
            self._trace_row(t, kin, d, rel, clear, sl, ev, diag)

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
        for arr in (self.d_at, self.d_grid, self.min_clear, self.min_clear_after, self.stroke_end):
            arr[failed] = np.nan
        self.rel_at[failed] = np.nan
        return RunResult(
            analysis_times_s=np.asarray(self.sc.analysis.times_after_release_s),
            d_rel_m=self.d_at,
            rel_pos_m=self.rel_at,
            min_clearance_m=self.min_clear,
            min_clearance_time_s=self.min_clear_t,
            min_clearance_after_stroke_m=self.min_clear_after,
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
