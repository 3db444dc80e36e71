"""P(EVENT) at every point of a sweep (`sepmj sweep --event`), by the point's method.

* Monte Carlo: the proportion of the point's samples in which the event
  happens, among good samples, with its Clopper-Pearson 95% interval and the
  bound counting every failed sample as an event (`stats.probability`).
* FOSM: the normal law of the quantity's FOSM mean and standard deviation,
  with a dispersed safe distance as a second independent normal (as FOSM's
  P(d_rel < safe)).

On a vehicle the events are a pair's (PAIR:EVENT, any:recontact; see
`sepmj.uq.pairquantities`): FOSM reads the moments of the PAIR:QUANTITY from
its stats.json "quantities", Monte Carlo its samples column "PAIR.FIELD".
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sepmj.core.errors import SepmjError
from sepmj.core.schema import Scenario
from sepmj.uq import quantities, stats, uncertainty


def parse_events(texts: tuple[str, ...], sc: Scenario) -> list[quantities.Event]:
    """The sweep's EVENTs parsed against its (common) scenario."""
    paths = [q.path for q in uncertainty.resolve(sc)]
    return [quantities.parse_event(t, sc, paths) for t in texts]


def _fosm_moments(st: dict, q: quantities.Quantity) -> tuple[float | None, float | None]:
    if q.pair is not None:  # a vehicle's PAIR:QUANTITY: its stats.json "quantities" row
        o = st["quantities"][q.text]
    elif q.name in ("d_rel", "rel_x", "rel_y", "rel_z"):
        o = st["outputs"][q.stats_name][f"{q.time_s:g}"]
    elif q.name == "min_clearance":
        o = st["min_clearance_m"]
    else:
        o = st.get("quantities", {}).get(q.text)
        if o is None:
            raise SepmjError(f"{q.text}: FOSM gives no moments of it; use --method mc")
    return o["mean"], o["std"]


def fosm_probability(st: dict, ev: quantities.Event) -> dict:
    """P(EVENT) of a FOSM point from its stats.json content."""
    from scipy.stats import norm

    mean, std = _fosm_moments(st, ev.quantity)
    if ev.threshold_column is not None:  # a vehicle pair's safe distance, per world
        e = st["pairs"][ev.quantity.pair]["safe_distance"]
        thr, s_thr = e["mean"], e["std"]
    elif ev.threshold_param is not None:
        thr, s_thr = st["safe_distance_m"]["mean"], st["safe_distance_m"]["std"]
    else:
        thr, s_thr = ev.threshold, 0.0
    if mean is None or std is None:
        return {"p": None, "ci95": None, "basis": "not finite at every FOSM point"}
    s = float(np.hypot(std, s_thr))
    if s == 0:
        p = float(mean < thr) if ev.below else float(mean > thr)
    else:
        z = (thr - mean) / s
        p = float(norm.cdf(z)) if ev.below else float(norm.sf(z))
    return {"p": p, "ci95": None, "basis": "normal law of the FOSM mean and std"}


def mc_probability(
    point_dir: Path, sc: Scenario, ev: quantities.Event, table: dict | None = None
) -> dict:
    """P(EVENT) of a Monte Carlo point from its samples (Clopper-Pearson 95%).

    Args:
        table: the point's samples table when the caller has it loaded
            (`store.load_samples(point_dir)`), else read here.
    """
    from sepmj.uq import mcstats, store

    if table is None:
        table = store.load_samples(point_dir)
    params = uncertainty.resolve(sc)
    safe = mcstats.safe_distance(table, params, sc) if ev.threshold_param is not None else None
    with np.errstate(invalid="ignore"):
        event = ev.margin(table, safe) < 0
    p = stats.probability(event, ~table["failed"].astype(bool))
    p["basis"] = "sample proportion among good samples, Clopper-Pearson 95% interval"
    return p
