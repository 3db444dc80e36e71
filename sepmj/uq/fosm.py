"""FOSM (paper Eq. 7.1): one batch of the 2P + 1 central-difference points."""

from __future__ import annotations

from dataclasses import asdict

import numpy as np

from sepmj.core.errors import SepmjError
from sepmj.core.schema import Scenario
from sepmj.exec import worker
from sepmj.uq import quantities, review, uncertainty, vehicle
from sepmj.uq.mc import run_samples, sample_columns
from sepmj.uq.mcstats import OUTPUT_NAMES, grid_times, outputs_at, tables_outside_grid
from sepmj.uq.stats import normal_below


def run_fosm(sc: Scenario, *, nthread: int = 0) -> dict:
    """FOSM (Eq. 7.1) of the scenario: one batch of 2P + 1 worlds; the stats.json content
    (a vehicle's, per pair: `sepmj.uq.vehicle.run_fosm`)."""
    if vehicle.is_vehicle(sc):
        return vehicle.run_fosm(sc, nthread=nthread)
    params = uncertainty.resolve(sc)
    if not params:
        raise SepmjError("the scenario has no [[dispersions]]: nothing to disperse")
    corr = uncertainty.correlation_matrix(sc)
    pts = uncertainty.fosm_points(params)
    res = run_samples(sc, params, pts, nthread=nthread)
    if res.failed.any():
        bad = [int(i) for i in np.nonzero(res.failed)[0]]
        raise SepmjError(f"FOSM points {bad} diverged: {res.fail_reason[bad[0]]}")
    sigma = np.array([q.sigma for q in params])
    times = sc.analysis.times_after_release_s
    outputs: dict = {k: {} for k in OUTPUT_NAMES}
    p_unsafe = {}
    safe_mom = None
    paths = [q.path for q in params]
    cols = sample_columns(res)
    for j, t in enumerate(times):
        key = f"{t:g}"
        for name, f in outputs_at(cols, j).items():
            mo = uncertainty.fosm_moments(f, sigma, corr)
            outputs[name][key] = {
                "mean": float(mo.mean),
                "std": float(mo.std),
                "minus3sigma": float(mo.mean - 3 * mo.std),
                "plus3sigma": float(mo.mean + 3 * mo.std),
                "first_order_mean": float(mo.value0),
                "second_order_term": float(mo.mean - mo.value0),
                "gradient": {q.path: float(g) for q, g in zip(params, mo.grad, strict=True)},
                "importance": {
                    q.path: float(v) for q, v in zip(params, mo.importance, strict=True)
                },
            }
        # P(d_rel < safe) with d and the safe distance normal (FOSM's assumption)
        from scipy.stats import norm

        od = outputs["d_rel_m"][key]
        if "analysis.safe_distance_m" in paths:
            qs = params[paths.index("analysis.safe_distance_m")]
            ms, ss = qs.nominal, qs.sigma
        else:
            ms, ss = sc.analysis.safe_distance_m, 0.0
        safe_mom = (ms, ss)
        z = (ms - od["mean"]) / np.hypot(od["std"], ss)
        p_unsafe[key] = {"p": float(norm.cdf(z)), "z": float(z)}
    # P(recontact) in FOSM's normal reading of the minimum clearance: the
    # engine flags recontact exactly when min_clearance_m <= the threshold.
    clear = uncertainty.fosm_moments(res.min_clearance_m, sigma, corr)
    thr = sc.analysis.recontact_threshold_m
    p_recontact = normal_below(thr, float(clear.mean), float(clear.std))
    p_recontact["basis"] = "normal law of the FOSM mean and std of min_clearance_m"
    grid = uncertainty.fosm_moments(res.d_rel_grid_m, sigma, corr)
    st = {
        "method": "fosm",
        "scenario": sc.name,
        "runs": len(pts),
        "failed": 0,
        "seed": None,
        "step_sigma": uncertainty.FOSM_STEP_SIGMA,
        "analysis_times_s": list(times),
        "parameters": [asdict(q) for q in params],
        "dispersions": review.dispersion_table(sc),
        "reference": review.reference_of(sc),
        "outputs": outputs,
        "p_unsafe": p_unsafe,
        "safe_distance_m": {"mean": safe_mom[0], "std": safe_mom[1]},
        "min_clearance_m": {"mean": float(clear.mean), "std": float(clear.std)},
        "p_recontact": p_recontact,
        "quantities": _quantity_moments(cols, sc, params, sigma, corr),
        "grid": {
            "t_s": grid_times(sc, len(grid.mean)),
            "mean": grid.mean.tolist(),
            "std": grid.std.tolist(),
            "nominal": grid.value0.tolist(),
        },
        "points": {"inputs": pts.tolist(), "d_rel_m": res.d_rel_m.tolist()},
        # over the 2P + 1 points, "index" a point's row in points.inputs
        "tables_outside_grid": tables_outside_grid({"index": np.arange(len(pts)), **cols}, sc),
    }
    return st


def _quantity_moments(cols: dict, sc: Scenario, params, sigma, corr) -> dict:
    """FOSM mean and std of every review quantity (`quantities.review_quantities`),
    keyed by QUANTITY text; a quantity not finite at every point (a distance never
    reached) has none."""
    out = {}
    for qt in quantities.review_quantities(sc):
        f = qt.values(cols)
        if not np.all(np.isfinite(f)):
            out[qt.text] = {"unit": qt.unit, "mean": None, "std": None,
                           "note": "not finite at every FOSM point"}  # fmt: skip
            continue
        mo = uncertainty.fosm_moments(f, sigma, corr)
        out[qt.text] = {
            "unit": qt.unit,
            "mean": float(mo.mean),
            "std": float(mo.std),
            "minus3sigma": float(mo.mean - 3 * mo.std),
            "plus3sigma": float(mo.mean + 3 * mo.std),
            "importance": {q.path: float(v) for q, v in zip(params, mo.importance, strict=True)},
        }
    return out


def fosm_task(sc: Scenario, nthread: int = 1) -> dict:
    """The task an executor runs: FOSM of scenario sc; stats.json content."""
    worker.setup()
    return run_fosm(sc, nthread=nthread)
