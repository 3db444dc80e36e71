"""A vehicle run's summary (`summary.json`) and its one-screen text.

`summary.json` of a vehicle scenario holds `bodies` (one entry per body: its
mass, degrees of freedom and final state) and `pairs` (one entry per listed
pair: its analysis times and their clock (`times_relative_to`: "run" or
"open", after the pair's opening), d_rel and clearance there, when it opened
(no mechanism joins its bodies), the clearance minimum after the opening and
when, recontact, the world's safe distance and when it was reached, the
relative attitude angle and rate at the analysis times, when d_rel reached each
`analysis.reach_distances_m`, and each clearance window's minimum), with the
mechanisms' release times, each spring's stroke end and each parachute's line
stretch (`events_s`), the run's status and
`tables_outside_grid` (per table axis, `sepmj.sim.tablerange.vehicle_axes`: the
fraction of steps it was queried outside its grid, as the paper case's summary
has it, `sepmj.views.summary.tables_outside_grid`). On the
WGS-84 Earth (`earth`: "wgs84") each body's final state also has `geodetic`:
latitude, longitude, geodetic height and the NED velocity relative to the
Earth (`sepmj.physics.wgs84.nesc_outputs`); `pos_m` and `vel_m_s` are ECI.
"""

from __future__ import annotations

import math

import numpy as np

from sepmj.physics import wgs84
from sepmj.views.summary import tables_outside_grid


def _f(x) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def summarize(res, world: int = 0) -> dict:
    """The summary dict of world `world` of a `VehicleResult`."""
    sc = res.scenario
    w = world
    bodies = []
    tr = res.trace
    for k, b in enumerate(sc.bodies):
        e = {"name": b.name, "dof": b.dof, "mass_kg": b.mass_kg}
        if tr is not None:
            e["final"] = {
                "t_s": _f(tr["t_s"][-1, w]),
                "pos_m": [_f(x) for x in tr["pos_m"][-1, w, k]],
                "vel_m_s": [_f(x) for x in tr["vel_m_s"][-1, w, k]],
                "mach": _f(tr["mach"][-1, w, k]),
            }
            if sc.environment.earth == "wgs84":  # ECI: the geodetic state says more
                g = wgs84.nesc_outputs(
                    tr["t_s"][-1:, w], tr["pos_m"][-1:, w, k], tr["vel_m_s"][-1:, w, k],
                    tr["quat_wxyz"][-1:, w, k], tr["rates_rad_s"][-1:, w, k],
                )  # fmt: skip
                e["final"]["geodetic"] = {
                    key: _f(g[key][0])
                    for key in ("lat_deg", "lon_deg", "alt_m", "v_north_m_s", "v_east_m_s",
                                "v_down_m_s")
                }  # fmt: skip
        bodies.append(e)
    pairs = []
    refs = {q.name: q.d_rel_reference for q in sc.pairs}
    for p in res.pairs:
        pairs.append(
            {
                "name": p.name,
                "a": p.a,
                "b": p.b,
                "analysis_times_s": [float(t) for t in p.analysis_times_s],
                "d_rel_m": [_f(x) for x in p.d_rel_m[w]],
                "clearance_at_m": [_f(x) for x in p.clearance_at_m[w]],
                "rel_angle_deg": [_f(x) for x in p.rel_angle_deg[w]],
                "rel_rate_deg_s": [_f(x) for x in p.rel_rate_deg_s[w]],
                "opened_time_s": _f(p.opened_time_s[w]),
                "min_clearance_m": _f(p.min_clearance_m[w]),
                "min_clearance_time_s": _f(p.min_clearance_time_s[w]),
                "recontact": bool(p.recontact[w]),
                "recontact_threshold_m": p.threshold_m,
                "safe_distance_m": float(p.safe_distance_m[w]),
                "safe_measure": p.safe_measure,
                "d_rel_reference": refs[p.name],
                "t_reach_safe_s": _f(p.t_reach_safe_s[w]),
                "t_reach": [
                    {"distance_m": float(dist), "t_s": _f(p.t_reach_s[w, j])}
                    for j, dist in enumerate(p.reach_distances_m)
                ],
                "d_rel_end_m": _f(p.d_rel_end_m[w]),
                "clearance_end_m": _f(p.clearance_end_m[w]),
                "times_relative_to": p.times_relative_to,
                "clearance_windows": [
                    {
                        "t0_s": float(t0),
                        "t1_s": float(t1),
                        "min_clearance_m": _f(p.min_clearance_window_m[w, j]),
                        "time_s": _f(p.min_clearance_window_time_s[w, j]),
                    }
                    for j, (t0, t1) in enumerate(p.clearance_windows_s)
                ],
            }
        )
    return {
        "scenario": sc.name,
        "description": sc.description,
        "format": "vehicle",
        "earth": sc.environment.earth,
        "end_s": sc.analysis.end_after_release_s,
        "failed": bool(res.failed[w]),
        "fail_reason": res.fail_reason[w],
        "fail_time_s": _f(res.fail_time_s[w]),
        "releases_s": {k: _f(v[w]) for k, v in res.release_time_s.items()},
        "events_s": {
            "stroke_end": {k: _f(v[w]) for k, v in (res.stroke_end_s or {}).items()},
            "line_stretch": {k: _f(v[w]) for k, v in (res.line_stretch_s or {}).items()},
        },
        "tables_outside_grid": tables_outside_grid(res, sc, w),
        "bodies": bodies,
        "pairs": pairs,
    }


def _n(x, fmt: str) -> str:
    return "n/a" if x is None else format(x, fmt)


def format_text(s: dict) -> str:
    """The summary as a short text block."""
    lines = [f"sepmj: {s['scenario']}: {len(s['bodies'])} bodies, {len(s['pairs'])} pairs"]
    if s["failed"]:
        lines.append(f"  FAILED at +{_n(s['fail_time_s'], '.3f')} s: {s['fail_reason']}")
    for b in s["bodies"]:
        f = b.get("final")
        if f and "geodetic" in f:
            g = f["geodetic"]
            v = [g[k] for k in ("v_north_m_s", "v_east_m_s", "v_down_m_s")]
            lines.append(
                f"  {b['name']}: at +{_n(f['t_s'], '.2f')} s, lat {_n(g['lat_deg'], '.6f')} deg, "
                f"lon {_n(g['lon_deg'], '.6f')} deg, alt {_n(g['alt_m'], '.1f')} m (geodetic), "
                f"speed {_n(math.hypot(*v), '.2f')} m/s over the Earth, Mach {_n(f['mach'], '.3f')}"
            )
        elif f:
            lines.append(
                f"  {b['name']}: at +{_n(f['t_s'], '.2f')} s, z {_n(f['pos_m'][2], '.1f')} m, "
                f"speed {_n(math.hypot(*f['vel_m_s']), '.2f')} m/s, Mach {_n(f['mach'], '.3f')}"
            )
    for name, t in s["releases_s"].items():
        lines.append(
            f"  {name} released at +{_n(t, '.3f')} s"
            if t is not None
            else f"  {name}: never released"
        )
    for kind, what in (("stroke_end", "stroke end"), ("line_stretch", "line stretch")):
        for name, t in s.get("events_s", {}).get(kind, {}).items():
            lines.append(f"  {name} {what} at +{_n(t, '.3f')} s" if t is not None
                         else f"  {name}: no {what} in the run")  # fmt: skip
    for p in s["pairs"]:
        after = " after its opening" if p.get("times_relative_to") == "open" else ""
        at = ", ".join(
            f"{_n(d, '.3f')} m at +{t:g} s{after}"
            for t, d in zip(p["analysis_times_s"], p["d_rel_m"], strict=True)
        )
        lines.append(f"  {p['name']}: d_rel {at}" if at else f"  {p['name']}:")
        lines.append(
            f"    opened at +{p['opened_time_s']:.3f} s (no mechanism joins it)"
            if p["opened_time_s"] is not None
            else "    never opened in the run (joined, or never beyond the threshold)"
        )
        lines.append(
            f"    min clearance {_n(p['min_clearance_m'], '.4f')} m"
            f" at +{_n(p['min_clearance_time_s'], '.3f')} s"
            f"; recontact: {'YES' if p['recontact'] else 'no'}"
            f"; safe {p['safe_measure']} {p['safe_distance_m']:g} m reached at "
            + (
                f"+{p['t_reach_safe_s']:.3f} s"
                if p["t_reach_safe_s"] is not None
                else "n/a (not in the run)"
            )
        )
        if "rel_angle_deg" in p and p["analysis_times_s"]:
            lines.append(
                "    relative angle, rate: "
                + ", ".join(
                    f"{_n(a, '.2f')} deg, {_n(r, '.2f')} deg/s at +{t:g} s{after}"
                    for t, a, r in zip(
                        p["analysis_times_s"], p["rel_angle_deg"], p["rel_rate_deg_s"], strict=True
                    )
                )
            )
        for r in p.get("t_reach", ()):
            lines.append(
                f"    d_rel {r['distance_m']:g} m reached at "
                + (f"+{r['t_s']:.3f} s" if r["t_s"] is not None else "n/a (not in the run)")
            )
        for win in p.get("clearance_windows", ()):
            lines.append(
                f"    min clearance over [{win['t0_s']:g}, {win['t1_s']:g}] s{after}: "
                + (
                    f"{win['min_clearance_m']:.4f} m at +{win['time_s']:.3f} s"
                    if win["min_clearance_m"] is not None
                    else "n/a (the run does not reach it)"
                )
            )
    return "\n".join(lines)


def first_world(a: np.ndarray) -> np.ndarray:
    return a[:, 0]
