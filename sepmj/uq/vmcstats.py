"""stats.json of a vehicle's Monte Carlo campaign, per pair (`sepmj.uq.vehicle`):
the moments, percentiles and 95% intervals of each pair's outputs (d_rel,
clearance, relative angle and rate at the analysis times, the reach times),
P(recontact) and, at each analysis time, P(unsafe): the pair's safe measure
below its safe distance, each sample's own (a dispersed safe distance varies
per sample); P(recontact) of any pair; each spring's stroke end and each
parachute's line stretch (`mechanisms`). The same interval rules as the paper
format's (`sepmj.uq.mcstats`: i.i.d. or randomized-QMC replicates)."""

from __future__ import annotations

from dataclasses import asdict

import numpy as np

from sepmj.core.vschema import VehicleScenario
from sepmj.uq import mcstats, quantities, review, stats


def _moments(x: np.ndarray, ok: np.ndarray, rep, replicates) -> dict:
    m = stats.moments(x[ok])
    if replicates:
        m |= mcstats._rqmc_moments(x, ok, rep, replicates)
    elif np.isfinite(x[ok]).sum() > 1:
        m["ci95_mean"] = list(stats.mean_ci(x[ok & np.isfinite(x)]))
    return m


def _probability(event: np.ndarray, ok: np.ndarray, rep, replicates) -> dict:
    event = np.asarray(event, bool)
    if replicates:
        return mcstats._rqmc_probability(event, ok, rep, replicates)
    return stats.probability(event, ok)


# A pair's outputs at the analysis times: (stats.json key, samples field).
AT_OUTPUTS = (
    ("d_rel_m", "d_rel_m"),
    ("clearance_m", "clearance_at_m"),
    ("rel_angle_deg", "rel_angle_deg"),
    ("rel_rate_deg_s", "rel_rate_deg_s"),
)
# The time quantities that may never happen in a run (inf): their "never" share.
NEVER = ("t_reach", "stroke_end", "line_stretch")


def _mechanisms(table: dict, sc: VehicleScenario, ok: np.ndarray) -> dict:
    """Each spring's stroke_end_s and each parachute's line_stretch_s: moments
    of the run times, s, and the share that never happened."""
    out: dict = {}
    for key, items in (("stroke_end_s", sc.springs), ("line_stretch_s", sc.parachutes)):
        for m in items:
            x = np.asarray(table[f"{key}:{m.name}"], float)
            entry = stats.moments(x[ok]) | {"never": stats.probability(np.isinf(x), ok)}
            out.setdefault(m.name, {})[key] = entry
    return out


def mc_stats(table: dict, params, sc: VehicleScenario, cfg) -> dict:
    """stats.json content of a vehicle's Monte Carlo campaign: per pair, the
    moments of each output and P(recontact); P(recontact) of any pair."""
    failed = table["failed"].astype(bool)
    ok = ~failed
    rqmc = cfg.sampler != "random"
    replicates = cfg.replicates if rqmc else None
    rep = table["index"] % cfg.replicates if rqmc else None
    times = list(sc.analysis.times_after_release_s)
    pairs: dict = {}
    outputs: dict = {}
    for p in sc.pairs:
        col = lambda f, p=p: np.asarray(table[f"{p.name}.{f}"], dtype=float)  # noqa: E731
        e: dict = {"a": p.a, "b": p.b, "safe_measure": p.safe_measure}
        e["safe_distance_m"] = float(p.safe_distance_m or sc.analysis.safe_distance_m)
        safe = col("safe_distance_m")
        e["safe_distance"] = stats.moments(safe[ok])  # the samples' own
        for key, field in AT_OUTPUTS:
            e[key] = {f"{t:g}": _moments(col(field)[:, j], ok, rep, replicates)
                      for j, t in enumerate(times)}  # fmt: skip
            outputs[f"{p.name}.{key}"] = e[key]
        measure = col("d_rel_m" if p.safe_measure == "d_rel" else "clearance_at_m")
        with np.errstate(invalid="ignore"):
            e["p_unsafe"] = {f"{t:g}": _probability(measure[:, j] < safe, ok, rep, replicates)
                             for j, t in enumerate(times)}  # fmt: skip
        e["t_reach_s"] = {
            f"{d:g}": (
                lambda x: stats.moments(x[ok]) | {"never": stats.probability(np.isinf(x), ok)}
            )(col("t_reach_s")[:, j])
            for j, d in enumerate(sc.analysis.reach_distances_m)
        }
        for field in ("min_clearance_m", "d_rel_end_m", "clearance_end_m"):
            e[field] = _moments(col(field), ok, rep, replicates)
        reach = col("t_reach_safe_s")
        e["t_reach_safe_s"] = stats.moments(reach[ok]) | {
            "never": stats.probability(np.isinf(reach), ok)
        }
        e["p_recontact"] = _probability(table[f"{p.name}.recontact"], ok, rep, replicates)
        pairs[p.name] = e
    quantity_stats = {}
    for q in quantities.pair_quantities(sc):
        x = q.values(table)
        m = stats.moments(x[ok]) | {"unit": q.unit}
        if q.name in NEVER:
            m["never"] = stats.probability(np.isinf(x), ok)
        quantity_stats[q.text] = m
    return {
        "method": "mc",
        "format": "vehicle",
        "scenario": sc.name,
        "runs": len(table["index"]),
        "failed": int(failed.sum()),
        "failed_samples": [
            {
                "index": int(i),
                "reason": str(table["fail_reason"][k]),
                "inputs": {q.path: float(table["inputs"][k, c]) for c, q in enumerate(params)},
            }
            for k, i in enumerate(table["index"])
            if failed[k]
        ],
        "seed": int(cfg.seed),
        "chunk_size": int(cfg.chunk_size),
        "analysis_times_s": times,
        "times_relative_to": sc.analysis.times_relative_to,
        "parameters": [asdict(q) for q in params],
        "dispersions": review.dispersion_table(sc),
        "reference": review.reference_of(sc),
        "pairs": pairs,
        "outputs": outputs,
        "p_unsafe": {},
        "p_recontact": _probability(table["recontact"], ok, rep, replicates),
        "p_recontact_basis": "some listed pair recontacts (any:recontact)",
        "design": {
            "sampler": cfg.sampler,
            "replicates": cfg.replicates,
            "intervals": (
                "Student t over the R independent replicate estimates (randomized QMC)"
                if rqmc
                else "i.i.d.: Student t for means, Clopper-Pearson for probabilities"
            ),
        },
        "quantities": quantity_stats,
        "mechanisms": _mechanisms(table, sc, ok),
        "tables_outside_grid": mcstats.tables_outside_grid(table, sc),
    }
