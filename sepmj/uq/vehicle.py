"""The statistics of a vehicle scenario, pair by pair: samples columns, stats.json,
samples.csv and FOSM.

A vehicle (`sepmj.core.vschema.VehicleScenario`) runs on `VehicleEngine`; each
listed pair "A-B" gives the columns "A-B.FIELD" of the samples table, FIELD a
`PairResult` field (`PAIR_FIELDS`): d_rel_m, clearance_at_m, rel_angle_deg
and rel_rate_deg_s (n, A) at the analysis times, safe_distance_m (the
sample's own), min_clearance_m, recontact, t_reach_safe_s, ... (n,),
min_clearance_window_m / _time_s (n, W) over the clearance windows and
t_reach_s (n, R) at analysis.reach_distances_m. Beside them:
"any.min_clearance_m" (the smallest of the pairs'), "recontact" (some pair
recontacts), "release_s:NAME" (when each weld and joint released, nan:
never), "stroke_end_s:SPRING" and "line_stretch_s:PARACHUTE" (inf: never),
"failed", "fail_time_s", "fail_reason", and per table axis
(`sepmj.sim.tablerange.vehicle_axes`) the paper format's "table_outside:KEY" and
"table_queried:KEY" (`sepmj.uq.tablecols`). The quantities and events on
them are `sepmj.uq.quantities`'s PAIR:QUANTITY.

A Monte Carlo campaign's stats.json is `sepmj.uq.vmcstats`. The paper
format's statistics (`sepmj.uq.mcstats`, `sepmj.uq.fosm`) are not touched:
these functions are called only for a vehicle scenario.
"""

from __future__ import annotations

import os
from dataclasses import asdict
from pathlib import Path

import numpy as np

from sepmj.core.errors import SepmjError
from sepmj.core.vschema import VehicleScenario
from sepmj.uq import quantities, review, uncertainty
from sepmj.uq.tablecols import TABLE_OUTSIDE, TABLE_QUERIED, table_columns, tables_outside_grid

# Each pair's fields at the analysis times, (n, A): one column per time in samples.csv.
AT_FIELDS = ("d_rel_m", "clearance_at_m", "rel_angle_deg", "rel_rate_deg_s")
AT_CSV = {"clearance_at_m": "clearance_m"}  # its samples.csv name, where it differs
PAIR_FIELDS = (
    "d_rel_m",
    "clearance_at_m",
    "rel_angle_deg",
    "rel_rate_deg_s",
    "safe_distance_m",
    "opened_time_s",
    "min_clearance_m",
    "min_clearance_time_s",
    "recontact",
    "t_reach_safe_s",
    "d_rel_end_m",
    "clearance_end_m",
)
# Each pair's clearance-window minima, (n, W): beside PAIR_FIELDS, one column
# per window in samples.csv ("PAIR.min_clearance_window_m@T0..T1").
WINDOW_FIELDS = ("min_clearance_window_m", "min_clearance_window_time_s")
# Each pair's first-reach times of analysis.reach_distances_m, (n, R):
# "PAIR.t_reach_s@D" in samples.csv.
REACH_FIELD = "t_reach_s"
RELEASE = "release_s:"
# Each spring's stroke end and each parachute's line stretch, run time s (inf: never).
STROKE_END = "stroke_end_s:"
LINE_STRETCH = "line_stretch_s:"


def is_vehicle(sc) -> bool:
    return isinstance(sc, VehicleScenario)


class VehicleColumns(dict):
    """A vehicle run's samples columns (module docstring): a dict that also reads
    as attributes (res.failed, res.fail_reason), as a paper `RunResult` does."""

    def __getattr__(self, key: str):
        try:
            return self[key]
        except KeyError:
            raise AttributeError(key) from None


def columns(res) -> VehicleColumns:
    """The samples columns of a `VehicleResult` of n worlds."""
    n = len(res.failed)
    cols: dict[str, np.ndarray] = {}
    for p in res.pairs:
        for f in (*PAIR_FIELDS, *WINDOW_FIELDS, REACH_FIELD):
            cols[f"{p.name}.{f}"] = np.array(getattr(p, f), copy=True)
    if res.pairs:
        mins = np.stack([p.min_clearance_m for p in res.pairs], 1)
        cols["any.min_clearance_m"] = np.min(mins, axis=1)
        cols["recontact"] = np.any(np.stack([p.recontact for p in res.pairs], 1), axis=1)
    else:
        cols["any.min_clearance_m"] = np.full(n, np.inf)
        cols["recontact"] = np.zeros(n, bool)
    for name, ts in res.release_time_s.items():
        cols[RELEASE + name] = np.asarray(ts, dtype=float)
    for prefix, d in ((STROKE_END, res.stroke_end_s), (LINE_STRETCH, res.line_stretch_s)):
        for name, ts in (d or {}).items():
            cols[prefix + name] = np.asarray(ts, dtype=float)
    cols["failed"] = np.asarray(res.failed, bool)
    cols["fail_time_s"] = np.asarray(res.fail_time_s, float)
    cols["fail_reason"] = np.array(res.fail_reason, dtype="U200")
    cols.update(table_columns(res))  # the paper format's columns of the same counts
    return VehicleColumns(cols)


def run_samples(sc: VehicleScenario, params, x: np.ndarray, *, nthread=1, step_callback=None):
    """Run the samples with inputs x (n, P) as one vehicle batch: their columns."""
    from sepmj.sim.nbody.engine import VehicleEngine

    ov = {q.path: x[:, k] for k, q in enumerate(params)}
    eng = VehicleEngine(sc, len(x), ov, nthread=nthread)
    return columns(eng.run(trace=False, step_callback=step_callback))


def nsteps(sc: VehicleScenario) -> int:
    """Engine steps of one world (progress accounting)."""
    return int(np.ceil(sc.analysis.end_after_release_s / sc.integration.timestep_s - 1e-9))


def write_csv(path: Path, table: dict, params, sc: VehicleScenario) -> None:
    """samples.csv of a vehicle: the inputs by path, then per pair and output one
    column "PAIR.OUTPUT" ("PAIR.d_rel_m@T" at each analysis time)."""
    times = sc.analysis.times_after_release_s
    cols: list[tuple[str, np.ndarray, str]] = [("index", table["index"], "d")]
    for k, q in enumerate(params):
        cols.append((f"in:{q.path}", table["inputs"][:, k], ".17g"))
    for p in sc.pairs:
        pre = p.name + "."
        for j, t in enumerate(times):
            for f in AT_FIELDS:
                cols.append((f"{pre}{AT_CSV.get(f, f)}@{t:g}", table[pre + f][:, j], ".17g"))
        for f in PAIR_FIELDS[len(AT_FIELDS) :]:
            if f == "recontact":
                cols.append((pre + f, table[pre + f].astype(int), "d"))
            else:
                cols.append((pre + f, table[pre + f], ".17g"))
        for j, (t0, t1) in enumerate(sc.analysis.clearance_windows_s):
            for f in WINDOW_FIELDS:
                cols.append((f"{pre}{f}@{t0:g}..{t1:g}", table[pre + f][:, j], ".17g"))
        for j, dist in enumerate(sc.analysis.reach_distances_m):
            cols.append((f"{pre}{REACH_FIELD}@{dist:g}", table[pre + REACH_FIELD][:, j], ".17g"))
    for k in (k for k in table if k.startswith((RELEASE, STROKE_END, LINE_STRETCH))):
        cols.append((k, table[k], ".17g"))
    for k in (k for k in table if k.startswith(TABLE_OUTSIDE)):
        key = k[len(TABLE_OUTSIDE) :]
        cols.append((k, table[k], ".17g"))
        for c, end in enumerate(("min", "max")):
            cols.append((f"{TABLE_QUERIED}{key}:{end}", table[TABLE_QUERIED + key][:, c], ".17g"))
    cols += [
        ("any.min_clearance_m", table["any.min_clearance_m"], ".17g"),
        ("recontact", table["recontact"].astype(int), "d"),
        ("failed", table["failed"].astype(int), "d"),
    ]
    lines = [",".join([c[0] for c in cols] + ["fail_reason"])]
    for i in range(len(table["index"])):
        row = [format(c[1][i], c[2]) for c in cols]
        row.append('"' + str(table["fail_reason"][i]).replace('"', "'") + '"')
        lines.append(",".join(row))
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text("\n".join(lines) + "\n")
    os.replace(tmp, path)


# ------------------------------------------------------------------ FOSM


def _fosm_entry(f: np.ndarray, params, sigma, corr) -> dict:
    if not np.all(np.isfinite(f)):
        return {"mean": None, "std": None, "note": "not finite at every FOSM point"}
    mo = uncertainty.fosm_moments(f, sigma, corr)
    return {
        "mean": float(mo.mean),
        "std": float(mo.std),
        "minus3sigma": float(mo.mean - 3 * mo.std),
        "plus3sigma": float(mo.mean + 3 * mo.std),
        "first_order_mean": float(mo.value0),
        "second_order_term": float(mo.mean - mo.value0),
        "gradient": {q.path: float(g) for q, g in zip(params, mo.grad, strict=True)},
        "importance": {q.path: float(v) for q, v in zip(params, mo.importance, strict=True)},
    }


def _below(x: float, e: dict) -> dict:
    """P(output <= x) in the normal law of a FOSM entry; p None if it has no moments."""
    from sepmj.uq import stats  # not at import: a Monte Carlo worker starts without scipy.stats

    nan = float("nan")
    mean, std = e["mean"], e["std"]
    return stats.normal_below(x, nan if mean is None else mean, nan if std is None else std)


def run_fosm(sc: VehicleScenario, *, nthread: int = 0) -> dict:
    """FOSM (Eq. 7.1) of a vehicle: the 2P + 1 points as one batch; per pair the
    moments of each output and P(recontact) in the normal reading of min_clearance."""
    params = uncertainty.resolve(sc)
    if not params:
        raise SepmjError("the scenario has no [[dispersions]]: nothing to disperse")
    corr = uncertainty.correlation_matrix(sc)
    pts = uncertainty.fosm_points(params)
    cols = run_samples(sc, params, pts, nthread=nthread)
    if cols.failed.any():
        bad = [int(i) for i in np.nonzero(cols.failed)[0]]
        raise SepmjError(f"FOSM points {bad} diverged: {cols.fail_reason[bad[0]]}")
    sigma = np.array([q.sigma for q in params])
    times = list(sc.analysis.times_after_release_s)
    thr = sc.analysis.recontact_threshold_m
    basis = "normal law of the FOSM mean and std of min_clearance_m"
    pairs: dict = {}
    outputs: dict = {}
    for p in sc.pairs:
        pre = p.name + "."
        e: dict = {"a": p.a, "b": p.b, "safe_measure": p.safe_measure}
        e["safe_distance_m"] = float(p.safe_distance_m or sc.analysis.safe_distance_m)
        # the per-world safe distance's moments (a dispersed one: its own law's)
        e["safe_distance"] = _fosm_entry(cols[pre + "safe_distance_m"], params, sigma, corr)
        for key, field in (
            ("d_rel_m", "d_rel_m"),
            ("clearance_m", "clearance_at_m"),
            ("rel_angle_deg", "rel_angle_deg"),
            ("rel_rate_deg_s", "rel_rate_deg_s"),
        ):
            e[key] = {f"{t:g}": _fosm_entry(cols[pre + field][:, j], params, sigma, corr)
                      for j, t in enumerate(times)}  # fmt: skip
            outputs[pre + key] = e[key]
        for field in ("min_clearance_m", "t_reach_safe_s", "d_rel_end_m", "clearance_end_m"):
            e[field] = _fosm_entry(cols[pre + field], params, sigma, corr)
        mc_ = e["min_clearance_m"]
        e["p_recontact"] = _below(thr, mc_) | {"basis": basis}
        # P(unsafe): the normal law of the margin measure - safe distance, each
        # point's own safe distance (a dispersed one moves with its input)
        measure = cols[pre + ("d_rel_m" if p.safe_measure == "d_rel" else "clearance_at_m")]
        margin = measure - cols[pre + "safe_distance_m"][:, None]
        e["p_unsafe"] = {
            f"{t:g}": _below(0.0, _fosm_entry(margin[:, j], params, sigma, corr))
            | {"basis": "normal law of the FOSM mean and std of the safe measure's margin"}
            for j, t in enumerate(times)
        }
        pairs[p.name] = e
    any_c = _fosm_entry(cols["any.min_clearance_m"], params, sigma, corr)
    p_any = _below(thr, any_c)
    p_any["basis"] = "normal law of the FOSM mean and std of any.min_clearance_m"
    quantity_stats = {}
    for q in quantities.pair_quantities(sc):
        quantity_stats[q.text] = {"unit": q.unit} | _fosm_entry(q.values(cols), params, sigma, corr)
    return {
        "method": "fosm",
        "format": "vehicle",
        "scenario": sc.name,
        "runs": len(pts),
        "failed": 0,
        "seed": None,
        "step_sigma": uncertainty.FOSM_STEP_SIGMA,
        "analysis_times_s": times,
        "times_relative_to": sc.analysis.times_relative_to,
        "parameters": [asdict(q) for q in params],
        "dispersions": review.dispersion_table(sc),
        "reference": review.reference_of(sc),
        "pairs": pairs,
        "outputs": {
            k: {t: o for t, o in v.items() if o["mean"] is not None} for k, v in outputs.items()
        },  # fmt: skip
        "p_unsafe": {},
        "min_clearance_m": {"mean": any_c["mean"], "std": any_c["std"]},
        "p_recontact": p_any,
        "quantities": quantity_stats,
        "points": {"inputs": pts.tolist()},
        "tables_outside_grid": tables_outside_grid({"index": np.arange(len(pts)), **cols}, sc),
    }
