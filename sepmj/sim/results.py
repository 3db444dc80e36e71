"""What a run of N worlds returns: its outputs and, when traced, its time series."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class Trace:
    """Time series of a run, sampled every `Analysis.trace_interval_s`.

    Every array has a leading (T, N, ...) layout: T samples of N worlds.
    Positions are the bodies' frame origins (each stage's CG as in Table 2; the
    parachute's point mass), world (launch-site) frame, m; quaternions w-first.
    """

    t_s: list = field(default_factory=list)
    series: dict = field(default_factory=dict)

    def add(self, t: float, **values: np.ndarray) -> None:
        self.t_s.append(t)
        for k, v in values.items():
            self.series.setdefault(k, []).append(np.array(v, copy=True))

    def arrays(self) -> dict[str, np.ndarray]:
        out = {k: np.stack(v) for k, v in self.series.items()}
        out["t_s"] = np.asarray(self.t_s)
        return out


@dataclass(frozen=True)
class RunResult:
    """Outputs of a batch of N worlds.

    Attributes:
        analysis_times_s: (A,) analysis times after release, s.
        d_rel_m: (N, A) CG-to-CG distance (Eq. 5.12) at the analysis times, m.
        rel_pos_m: (N, A, 3) payload CG minus booster CG, launch-site frame, m.
        min_clearance_m, min_clearance_time_s: (N,) smallest surface-to-surface
            distance from release on, once it has first opened beyond the
            recontact threshold (docs/explanation/statistics.md, "Recontact"), and when
            (after release);
            minima are refined between steps (`sepmj.sim.minima`).
        min_clearance_after_stroke_m, min_clearance_after_stroke_time_s: (N,)
            the same, from the spring stroke's end on, and when.
        recontact: (N,) bool, min_clearance_m at or below the recontact threshold:
            the clearance fell to it after it first opened beyond it.
        stroke_end_s: (N,) spring stroke end after release, s (interpolated).
        line_stretch_s: (N,) line stretch after release, s (inf if never).
        mach_at_sep, payload_axial_n_at_sep: (N,) at clamp release.
        grid_t_s: (G,) times after release of the d_rel grid; d_rel_grid_m (N, G).
        failed: (N,) bool; fail_reason: list of str ('' for good worlds);
        fail_time_s: (N,) s, nan for good worlds.
        model_values: path -> (N,) values read back from the compiled models.
        sensor_world_steps: world-steps that ran the clearance sensor (benchmarks).
        contact_world_steps: world-steps that ran collision (benchmarks).
        trace: the time series, or None.
        clearance_at_m: (N, A) clearance at the analysis times, m.
        rel_angle_deg: (N, A) angle between the stages' x axes at the analysis times.
        rel_rate_deg_s: (N, A) |relative angular velocity| at the analysis times.
        min_clearance_window_m, min_clearance_window_time_s: (N, W) smallest
            clearance over each `analysis.clearance_windows_s` window, and when.
        t_reach_s: (N, 1 + R) first time after release d_rel reaches the safe
            distance, then each `analysis.reach_distances_m`, s (inf: never).
            (see `sepmj.sim.measures`)
        table_outside_fraction: table axis key (`sepmj.sim.tablerange.axes`) ->
            (N,) fraction of the world's steps that queried it outside its grid,
            in [0, 1] (the steps a world ran: none after it failed).
        table_queried_range: the same keys -> (N, 2) the smallest and largest
            value queried, in the key's units (incidence in deg).
    """

    analysis_times_s: np.ndarray
    d_rel_m: np.ndarray
    rel_pos_m: np.ndarray
    min_clearance_m: np.ndarray
    min_clearance_time_s: np.ndarray
    min_clearance_after_stroke_m: np.ndarray
    recontact: np.ndarray
    stroke_end_s: np.ndarray
    line_stretch_s: np.ndarray
    mach_at_sep: np.ndarray
    payload_axial_n_at_sep: np.ndarray
    grid_t_s: np.ndarray
    d_rel_grid_m: np.ndarray
    failed: np.ndarray
    fail_reason: list
    fail_time_s: np.ndarray
    model_values: dict
    sensor_world_steps: int = 0
    trace: Trace | None = None
    contact_world_steps: int = 0
    clearance_at_m: np.ndarray | None = None
    rel_angle_deg: np.ndarray | None = None
    rel_rate_deg_s: np.ndarray | None = None
    min_clearance_window_m: np.ndarray | None = None
    min_clearance_window_time_s: np.ndarray | None = None
    t_reach_s: np.ndarray | None = None
    min_clearance_after_stroke_time_s: np.ndarray | None = None
    table_outside_fraction: dict = field(default_factory=dict)
    table_queried_range: dict = field(default_factory=dict)
