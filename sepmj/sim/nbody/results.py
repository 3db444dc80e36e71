"""What a vehicle run of N worlds returns: per pair, per body, and the trace."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class PairResult:
    """One listed pair's outputs, N worlds.

    Attributes:
        name, a, b: "a-b" and its bodies.
        safe_distance_m: (N,) the pair's safe distance in each world, m (a
            dispersed one: the sample's own; `watch.safe_distances`).
        threshold_m: its recontact threshold, m.
        analysis_times_s: (A,) the analysis times, s: on the run's clock, or
            after the pair's opening (times_relative_to "open").
        d_rel_m: (N, A) CG-to-CG distance at the analysis times, m (nan: a time
            the run does not reach).
        clearance_at_m: (N, A) surface-to-surface distance there, m.
        opened_time_s: (N,) run time s of the pair's opening: the first step at
            which no mechanism (weld, engaged joint, stowage pin) joins its two
            bodies, directly or through a chain of joined bodies, and its
            clearance exceeds the threshold (inf: never).
        min_clearance_m, min_clearance_time_s: (N,) the smallest clearance from
            the opening on, refined between steps, and when (run time, s); the
            clearance at the start and time 0 if it never opened.
        recontact: (N,) bool, min_clearance_m at or below the threshold once
            opened: the bodies came back together.
        times_relative_to: "run" or "open": the clock of the analysis times and
            the windows (`analysis.times_relative_to`).
        clearance_windows_s: (W, 2) the windows [t0, t1], s, on that clock.
        min_clearance_window_m, min_clearance_window_time_s: (N, W) the smallest
            clearance of the piecewise-linear clearance over each window, m, and
            when (run time, s); nan: a window the run does not reach.
        safe_measure: "d_rel" or "clearance", what the safe distance applies to.
        t_reach_safe_s: (N,) first time that measure reached the safe distance,
            s (interpolated; inf: never).
        d_rel_end_m, clearance_end_m: (N,) at the end of the run, m.
        rel_angle_deg: (N, A) the angle between the two bodies' x axes at the
            analysis times, deg in [0, 180] (nan: a time the run does not reach).
        rel_rate_deg_s: (N, A) |omega_b - omega_a| (world frame) there, deg/s.
        reach_distances_m: (R,) `analysis.reach_distances_m`.
        t_reach_s: (N, R) first time d_rel reached each, run time s
            (interpolated; inf: never).
    """

    name: str
    a: str
    b: str
    safe_distance_m: np.ndarray
    safe_measure: str
    threshold_m: float
    analysis_times_s: np.ndarray
    d_rel_m: np.ndarray
    clearance_at_m: np.ndarray
    opened_time_s: np.ndarray
    min_clearance_m: np.ndarray
    min_clearance_time_s: np.ndarray
    recontact: np.ndarray
    t_reach_safe_s: np.ndarray
    d_rel_end_m: np.ndarray
    clearance_end_m: np.ndarray
    times_relative_to: str = "run"
    clearance_windows_s: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    min_clearance_window_m: np.ndarray | None = None
    min_clearance_window_time_s: np.ndarray | None = None
    rel_angle_deg: np.ndarray | None = None
    rel_rate_deg_s: np.ndarray | None = None
    reach_distances_m: np.ndarray = field(default_factory=lambda: np.zeros(0))
    t_reach_s: np.ndarray | None = None


@dataclass(frozen=True)
class VehicleResult:
    """A vehicle run of N worlds.

    Attributes:
        scenario, compiled: what ran (`sepmj.sim.nbody.build.Compiled`).
        body_names: (B,) in the scenario's order.
        pairs: one `PairResult` per listed pair, in order.
        release_time_s: mechanism name -> (N,) s when it released (nan: never).
        failed: (N,) bool; fail_time_s (N,) s; fail_reason: N strings ('' if good).
        trace: None, or arrays of (T, N, ...) samples every trace interval:
            t_s (T, N); pos_m (T, N, B, 3) CG positions, launch-site frame, m;
            origin_m (T, N, B, 3) body frame origins; quat_wxyz (T, N, B, 4)
            body-to-world; vel_m_s (T, N, B, 3) CG velocities, m/s; rates_rad_s
            (T, N, B, 3) body rates in body axes; mach, q_pa (T, N, B);
            d_rel_m, clearance_m (T, N, P).
        events: (time s, text) of world 0's mechanism releases, in time order.
        line_stretch_s: parachute name -> (N,) s, its riser first taut (inf: never);
            its ejection is its release time.
        stroke_end_s: spring name -> (N,) s, when it first reached its free
            length, the end of its push (interpolated; inf: never).
        table_outside_fraction: table axis key (`sepmj.sim.tablerange.vehicle_axes`)
            -> (N,) fraction of the steps it was queried outside its grid (nan: no
            step counted); table_queried_range: key -> (N, 2) the queried min and
            max, in the key's units (`tablerange.Counter.result`).
    """

    scenario: object
    compiled: object
    body_names: tuple[str, ...]
    pairs: tuple[PairResult, ...]
    release_time_s: dict
    failed: np.ndarray
    fail_time_s: np.ndarray
    fail_reason: list
    trace: dict | None
    events: list
    line_stretch_s: dict = None
    table_outside_fraction: dict = None
    table_queried_range: dict = None
    stroke_end_s: dict = None

    def pair(self, name: str) -> PairResult:
        """The pair named "a-b" (or "b-a")."""
        for p in self.pairs:
            if name in (p.name, f"{p.b}-{p.a}"):
                return p
        raise KeyError(name)
