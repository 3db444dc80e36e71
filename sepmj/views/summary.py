"""The run summary: summary.json content and the one-screen text report."""

from __future__ import annotations

import math

from sepmj.core.schema import Scenario
from sepmj.sim import tablerange
from sepmj.sim.engine import RunResult


def _f(x: float) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def summarize(res: RunResult, sc: Scenario, world: int = 0) -> dict:
    """JSON-ready summary of one world of a run.

    Times are after clamp release, s; distances m; forces N.
    """
    i = world
    at = []
    for j, t in enumerate(res.analysis_times_s):
        x, y, z = (float(c) for c in res.rel_pos_m[i, j])
        at.append(
            {
                "t_after_release_s": float(t),
                "d_rel_m": _f(res.d_rel_m[i, j]),
                "rel_pos_m": {"x": _f(x), "y": _f(y), "z": _f(z)},
                "safe": bool(res.d_rel_m[i, j] >= sc.analysis.safe_distance_m),
                "clearance_m": _f(res.clearance_at_m[i, j]),
                "rel_angle_deg": _f(res.rel_angle_deg[i, j]),
                "rel_rate_deg_s": _f(res.rel_rate_deg_s[i, j]),
            }
        )
    a = sc.analysis
    windows = [
        {
            "t0_s": float(w[0]),
            "t1_s": float(w[1]),
            "min_clearance_m": _f(res.min_clearance_window_m[i, j]),
            "time_s": _f(res.min_clearance_window_time_s[i, j]),
        }
        for j, w in enumerate(a.clearance_windows_s)
    ]
    dists = [("safe", a.safe_distance_m)] + [(f"{d:g}", d) for d in a.reach_distances_m]
    reach = {
        key: {"distance_m": float(d), "t_s": _f(res.t_reach_s[i, j])}
        for j, (key, d) in enumerate(dists)
    }
    return {
        "scenario": sc.name,
        "description": sc.description,
        "analysis_times": at,
        "safe_distance_m": sc.analysis.safe_distance_m,
        "min_clearance_m": _f(res.min_clearance_m[i]),
        "min_clearance_time_s": _f(res.min_clearance_time_s[i]),
        "min_clearance_after_stroke_m": _f(res.min_clearance_after_stroke_m[i]),
        "min_clearance_after_stroke_time_s": _f(res.min_clearance_after_stroke_time_s[i]),
        "recontact": bool(res.recontact[i]),
        "clearance_windows": windows,
        "t_reach": reach,
        "spring_stroke_end_s": _f(res.stroke_end_s[i]),
        "line_stretch_s": _f(res.line_stretch_s[i]),
        "mach_at_separation": _f(res.mach_at_sep[i]),
        "payload_axial_force_at_separation_n": _f(res.payload_axial_n_at_sep[i]),
        "failed": bool(res.failed[i]),
        "fail_reason": res.fail_reason[i],
        "tables_outside_grid": tables_outside_grid(res, sc, i),
        **bodies_and_pairs(res, sc, i),
        "notes": {
            "d_rel": "CG to CG (paper Eq. 5.12), payload stage CG (Table 2 point) minus booster CG",
            "rel_pos_m": "launch-site frame: x downrange, y cross-range, z up",
            "min_clearance_m": "surface to surface between the stages' collision geometry, "
            "from release on once it has opened beyond the recontact threshold; recontact: "
            "min_clearance_m <= analysis.recontact_threshold_m",
            "times": "after clamp release",
            "rel_angle_deg": "angle between the stages' body x axes",
            "rel_rate_deg_s": "magnitude of the payload's minus the booster's angular velocity",
            "t_reach": "first time d_rel reaches the distance (null: never within the run)",
            "tables_outside_grid": "per table axis: the fraction of steps it was queried "
            "outside its grid (held at the end value there), the grid's ends and the range "
            "queried, in the key's units",
        },
    }


def bodies_and_pairs(res: RunResult, sc: Scenario, world: int = 0) -> dict:
    """`bodies` and `pairs` as a vehicle's summary has them (`sepmj.views.vsummary`),
    for the booster, payload and parachute and the pair booster-payload: the same
    numbers as the keys above, by body and by pair. Final states come from the
    trace (absent without one); the payload's is its stage CG (Table 2's point,
    with the stowed parachute), as in trajectory.csv."""
    i = world
    masses = {"booster": sc.booster.mass_kg, "payload": sc.payload.mass_kg,
              "chute": sc.parachute.mass_kg}  # fmt: skip
    tr = res.trace.arrays() if res.trace is not None else None
    vel = {"booster": "booster_vel", "payload": "payload_origin_vel", "chute": "chute_vel"}
    bodies = []
    for name, dof in (("booster", 6), ("payload", 6), ("chute", 3)):
        e = {"name": name, "dof": dof, "mass_kg": masses[name]}
        if tr is not None:
            e["final"] = {
                "t_s": _f(tr["t_s"][-1]),
                "pos_m": [_f(x) for x in tr[f"{name}_pos"][-1, i]],
                "vel_m_s": [_f(x) for x in tr[vel[name]][-1, i]],
                "mach": _f(tr[f"mach_{name}"][-1, i]),
            }
        bodies.append(e)
    a = sc.analysis
    pair = {
        "name": "booster-payload",
        "a": "booster",
        "b": "payload",
        "analysis_times_s": [float(t) for t in res.analysis_times_s],
        "d_rel_m": [_f(x) for x in res.d_rel_m[i]],
        "clearance_at_m": [_f(x) for x in res.clearance_at_m[i]],
        "min_clearance_m": _f(res.min_clearance_m[i]),
        "min_clearance_time_s": _f(res.min_clearance_time_s[i]),
        "recontact": bool(res.recontact[i]),
        "recontact_threshold_m": a.recontact_threshold_m,
        "safe_distance_m": a.safe_distance_m,
        "safe_measure": "d_rel",
        "t_reach_safe_s": _f(res.t_reach_s[i, 0]),
    }
    if tr is not None:
        pair["d_rel_end_m"] = _f(tr["d_rel"][-1, i])
        pair["clearance_end_m"] = _f(tr["clearance"][-1, i])
    return {"bodies": bodies, "pairs": [pair]}


def tables_outside_grid(res: RunResult, sc: Scenario, world: int = 0) -> dict:
    """Per table axis (`tablerange.axes`) of one world: {"fraction_of_steps",
    "grid": [lo, hi], "queried": [min, max], "unit"}, in the key's units."""
    out = {}
    for ax in tablerange.axes(sc):
        q = res.table_queried_range[ax.key][world]
        out[ax.key] = {
            "fraction_of_steps": _f(res.table_outside_fraction[ax.key][world]),
            "grid": list(ax.grid),
            "queried": [_f(q[0]), _f(q[1])],
            "unit": ax.unit,
        }
    return out


def table_warnings(entries: dict) -> list[str]:
    """The console's warning line per axis of `tables_outside_grid` used outside
    its grid; none when every table stayed inside."""
    return [
        "warning: "
        + tablerange.describe(k, e["grid"], e["queried"], e["fraction_of_steps"], e["unit"])
        + "; --strict-tables makes this an error"
        for k, e in entries.items()
        if e["fraction_of_steps"]
    ]


def _n(x: float | None, fmt: str, scale: float = 1.0) -> str:
    return "n/a" if x is None else format(x * scale, fmt)


def format_text(s: dict) -> str:
    """The one-screen text summary of `summarize` output (None prints as n/a)."""
    lines = [f"sepmj simulate: {s['scenario']} - {s['description']}"]
    if s["failed"]:
        lines.append(f"  RUN FAILED: {s['fail_reason']}")
    lines.append(
        f"  separation: Mach {_n(s['mach_at_separation'], '.3f')}, "
        f"payload axial force {_n(s['payload_axial_force_at_separation_n'], ',.0f')} N"
    )
    lines.append(
        f"  spring stroke ends at +{_n(s['spring_stroke_end_s'], '.1f', 1e3)} ms; "
        f"line stretch at +{_n(s['line_stretch_s'], '.3f')} s"
    )
    lines.append(f"  {'t after release':>16s} {'d_rel':>9s} {'x':>8s} {'y':>8s} {'z':>8s}")
    for a in s["analysis_times"]:
        r = a["rel_pos_m"]
        flag = "" if a["safe"] else f"  < safe {s['safe_distance_m']:g} m"
        lines.append(
            f"  {a['t_after_release_s']:14.2f} s {_n(a['d_rel_m'], '7.2f')} m "
            f"{_n(r['x'], '7.2f')} {_n(r['y'], '8.2f')} {_n(r['z'], '8.2f')}{flag}"
        )
    lines.append(
        f"  min clearance {_n(s['min_clearance_m'], '.4f')} m at "
        f"+{_n(s['min_clearance_time_s'], '.3f')} s; "
        f"after the stroke {_n(s['min_clearance_after_stroke_m'], '.3f')} m "
        f"at +{_n(s['min_clearance_after_stroke_time_s'], '.3f')} s; "
        f"recontact: {'YES' if s['recontact'] else 'no'}"
    )
    for w in s["clearance_windows"]:
        lines.append(
            f"  min clearance over +{w['t0_s']:g}..+{w['t1_s']:g} s: "
            f"{_n(w['min_clearance_m'], '.4f')} m at +{_n(w['time_s'], '.3f')} s"
        )
    for key, r in s["t_reach"].items():
        what = "the safe distance" if key == "safe" else "d_rel"
        when = "never" if r["t_s"] is None else f"at +{r['t_s']:.3f} s"
        lines.append(f"  {what} {r['distance_m']:g} m reached {when}")
    return "\n".join(lines)
