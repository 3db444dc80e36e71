"""The statistics of a finished Monte Carlo campaign (stats.json), as data."""

from __future__ import annotations

from dataclasses import asdict

import numpy as np

from sepmj.core.schema import Scenario
from sepmj.uq import quantities, review, stats, stopping
from sepmj.uq.store import CampaignConfig
from sepmj.uq.tablecols import tables_outside_grid  # noqa: F401  (re-exported)


def safe_distance(table: dict, params, sc: Scenario) -> np.ndarray:
    paths = [q.path for q in params]
    if "analysis.safe_distance_m" in paths:
        return table["inputs"][:, paths.index("analysis.safe_distance_m")]
    return np.full(len(table["index"]), sc.analysis.safe_distance_m)


OUTPUT_NAMES = ("d_rel_m", "rel_x_m", "rel_y_m", "rel_z_m")


def outputs_at(table: dict, j: int) -> dict[str, np.ndarray]:
    return {
        "d_rel_m": table["d_rel_m"][:, j],
        "rel_x_m": table["rel_pos_m"][:, j, 0],
        "rel_y_m": table["rel_pos_m"][:, j, 1],
        "rel_z_m": table["rel_pos_m"][:, j, 2],
    }


def mc_stats(table: dict, params, sc: Scenario, cfg: CampaignConfig) -> dict:
    """stats.json content of a Monte Carlo campaign."""
    failed = table["failed"].astype(bool)
    ok = ~failed
    times = sc.analysis.times_after_release_s
    safe = safe_distance(table, params, sc)
    outputs: dict = {k: {} for k in OUTPUT_NAMES}
    p_unsafe = {}
    rqmc = cfg.sampler != "random"
    rep = table["index"] % cfg.replicates if rqmc else None
    for j, t in enumerate(times):
        key = f"{t:g}"
        for name, x in outputs_at(table, j).items():
            m = stats.moments(x[ok])
            if rqmc:  # replicate intervals; i.i.d. formulas do not hold for QMC points
                m |= _rqmc_moments(x, ok, rep, cfg.replicates)
            else:
                m["ci95_mean"] = list(stats.mean_ci(x[ok])) if ok.sum() > 1 else None
                m["order_statistic_bounds"] = {
                    "upper_99.865_at_90": stats.order_statistic_bound(x[ok], upper=True),
                    "lower_0.135_at_90": stats.order_statistic_bound(x[ok], upper=False),
                }
            outputs[name][key] = m
        d = table["d_rel_m"][:, j]
        p_unsafe[key] = (
            _rqmc_probability(d < safe, ok, rep, cfg.replicates)
            if rqmc
            else stats.probability(d < safe, ok)
        )
    grid = table["d_rel_grid_m"][ok]
    return {
        "method": "mc",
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
        "analysis_times_s": list(times),
        "parameters": [asdict(q) for q in params],
        "dispersions": review.dispersion_table(sc),
        "reference": review.reference_of(sc),
        "outputs": outputs,
        "p_unsafe": p_unsafe,
        "p_recontact": (
            _rqmc_probability(table["recontact"].astype(bool), ok, rep, cfg.replicates)
            if rqmc
            else stats.probability(table["recontact"].astype(bool), ok)
        ),
        "design": {
            "sampler": cfg.sampler,
            "replicates": cfg.replicates,
            "intervals": (
                "Student t over the R independent replicate estimates (randomized QMC)"
                if rqmc
                else "i.i.d.: Student t for means, Clopper-Pearson for probabilities"
            ),
        },
        "min_clearance_after_stroke_m": stats.moments(table["min_clearance_after_stroke_m"][ok]),
        "quantities": quantity_stats(table, ok, sc, rep, cfg.replicates if rqmc else None),
        "worst_clearance_sample": worst_sample(table),
        "tables_outside_grid": tables_outside_grid(table, sc),
        "grid": {
            "t_s": grid_times(sc, grid.shape[1]),
            "mean": np.nanmean(grid, axis=0).tolist() if len(grid) else [],
            "std": np.nanstd(grid, axis=0, ddof=1).tolist() if len(grid) > 1 else [],
        },
    }


def quantity_stats(table: dict, ok: np.ndarray, sc: Scenario, rep, replicates) -> dict:
    """Moments of every review quantity (`quantities.review_quantities`) over the good
    samples, keyed by QUANTITY text; a campaign made before they were measured has
    none. A time to reach a distance that was never reached is +inf: it is left out
    of the moments and counted in `never`, with its probability."""
    out = {}
    for q in quantities.review_quantities(sc):
        if q.column not in table:
            continue
        x = q.values(table)
        m = stats.moments(x[ok])
        m["unit"] = q.unit
        if q.name == "t_reach":
            m["never"] = stats.probability(np.isinf(x), ok)
        elif replicates:
            m |= _rqmc_moments(x, ok, rep, replicates)
        elif ok.sum() > 1:
            m["ci95_mean"] = list(stats.mean_ci(x[ok]))
        out[q.text] = m
    return out


def grid_times(sc: Scenario, g: int) -> list[float]:
    return [round(0.05 * k, 10) for k in range(g)]


def worst_sample(table: dict) -> int | None:
    """Index of the good sample with the smallest clearance after the spring stroke."""
    ok = ~table["failed"].astype(bool)
    if not ok.any():
        return None
    c = np.where(ok, table["min_clearance_after_stroke_m"], np.inf)
    return int(table["index"][int(np.argmin(c))])


def _replicate_estimates(x: np.ndarray, rep: np.ndarray, r_count: int, f) -> np.ndarray:
    return np.array([f(x[rep == r]) for r in range(r_count)])


def _t_interval(v: np.ndarray) -> list[float] | None:
    m, h = stopping.replicate_mean_ci(v)
    return [m - h, m + h] if np.isfinite(h) else None


def _rqmc_moments(x: np.ndarray, ok: np.ndarray, rep: np.ndarray, r_count: int) -> dict:
    """95% intervals of the mean and std from R replicate estimates (failed excluded)."""
    xo = np.where(ok, x, np.nan)
    means = _replicate_estimates(xo, rep, r_count, lambda v: np.nanmean(v))
    stds = _replicate_estimates(xo, rep, r_count, lambda v: np.nanstd(v, ddof=1))
    return {"ci95_mean": _t_interval(means), "ci95_std": _t_interval(stds)}


def _rqmc_probability(event: np.ndarray, ok: np.ndarray, rep: np.ndarray, r_count: int) -> dict:
    """P(event) among good samples, its interval from the R replicate proportions,
    and the same with every failed sample counted as an event."""
    good = np.where(ok, event.astype(float), np.nan)
    worst = np.where(ok, event.astype(float), 1.0)
    p_r = _replicate_estimates(good, rep, r_count, lambda v: np.nanmean(v))
    w_r = _replicate_estimates(worst, rep, r_count, np.mean)
    n = int(ok.sum())
    k = int((event & ok).sum())
    # no event in any replicate: every replicate says 0 and the interval would
    # be [0, 0], which bounds nothing (use importance sampling for that)
    ci = _t_interval(p_r) if k else None
    ci_w = _t_interval(w_r) if worst.sum() else None
    clip = lambda c: None if c is None else [max(c[0], 0.0), min(c[1], 1.0)]  # noqa: E731
    return {
        "p": k / n if n else None,
        "count": k,
        "n": n,
        "ci95": clip(ci),
        "ci_method": f"Student t over {r_count} replicate proportions (randomized QMC)",
        "failed_counted_as_event": {"p": float(worst.mean()), "ci95": clip(ci_w)},
    }
