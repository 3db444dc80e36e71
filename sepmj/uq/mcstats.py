"""The statistics of a finished Monte Carlo campaign (stats.json), as data."""

from __future__ import annotations

from dataclasses import asdict

import numpy as np

from sepmj.core.schema import Scenario
from sepmj.uq import stats
from sepmj.uq.store import CampaignConfig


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
    for j, t in enumerate(times):
        key = f"{t:g}"
        for name, x in outputs_at(table, j).items():
            m = stats.moments(x[ok])
            m["order_statistic_bounds"] = {
                "upper_99.865_at_90": stats.order_statistic_bound(x[ok], upper=True),
                "lower_0.135_at_90": stats.order_statistic_bound(x[ok], upper=False),
            }
            outputs[name][key] = m
        d = table["d_rel_m"][:, j]
        p_unsafe[key] = stats.probability(d < safe, ok)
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
        "outputs": outputs,
        "p_unsafe": p_unsafe,
        "p_recontact": stats.probability(table["recontact"].astype(bool), ok),
        "min_clearance_after_stroke_m": stats.moments(table["min_clearance_after_stroke_m"][ok]),
        "worst_clearance_sample": worst_sample(table),
        "grid": {
            "t_s": grid_times(sc, grid.shape[1]),
            "mean": np.nanmean(grid, axis=0).tolist() if len(grid) else [],
            "std": np.nanstd(grid, axis=0, ddof=1).tolist() if len(grid) > 1 else [],
        },
    }


def grid_times(sc: Scenario, g: int) -> list[float]:
    return [round(0.05 * k, 10) for k in range(g)]


def worst_sample(table: dict) -> int | None:
    """Index of the good sample with the smallest clearance after the spring stroke."""
    ok = ~table["failed"].astype(bool)
    if not ok.any():
        return None
    c = np.where(ok, table["min_clearance_after_stroke_m"], np.inf)
    return int(table["index"][int(np.argmin(c))])
