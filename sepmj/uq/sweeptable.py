"""The table of a finished sweep: one row per grid point, the target's verdict,
sweep.json and sweep.csv (the figure is drawn by `sepmj.views.sweepplots`).

A vehicle's sweep (stats.json "format" "vehicle", `sepmj.uq.vehicle`) has the
same rows, pair by pair: for each listed pair "A-B", E and E +- 3 sigma of
d_rel and clearance at the analysis times and of min_clearance, P(unsafe) at
each analysis time (the event PAIR:MEASURE@T<safe, MEASURE the pair's
safe_measure, against its safe distance) and P(recontact); beside them
P(recontact of any pair) and the --event probabilities. sweep.csv names those
columns "PAIR:OUTPUT" (e.g. payload-fairing_left:p_unsafe@2).
"""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path

from sepmj.core.files import atomic_write_text
from sepmj.uq.sweep import POINTS, RESULT_CSV, RESULT_JSON, SweepConfig


def _interval(p: dict) -> list[float] | None:
    return list(p["ci95"]) if p.get("ci95") is not None else None


def point_row(
    cfg: SweepConfig, k: int, st: dict, target: float | None, out: Path | None = None
) -> dict:
    """One row of the sweep table (sweep.json "points" entry); out is the sweep
    directory, needed for its --event probabilities."""
    values = cfg.points()[k]
    row: dict = {
        "point": k,
        "values": {a.key: v for a, v in zip(cfg.axes, values, strict=True)},
        "dir": str(Path(POINTS) / f"{k:03d}"),
    }
    if "error" in st:
        return row | {"ok": False, "error": st["error"], "meets_target": None}
    if st.get("format") == "vehicle":
        return _vehicle_row(cfg, k, st, target, out, row)
    d_rel, p_unsafe = {}, {}
    for t, o in st["outputs"]["d_rel_m"].items():
        d_rel[t] = {key: o[key] for key in ("minus3sigma", "mean", "plus3sigma", "std")}
    for t, p in st["p_unsafe"].items():
        p_unsafe[t] = {"p": p["p"], "ci95": _interval(p)}
        if "failed_counted_as_event" in p:
            p_unsafe[t]["ci95_failed_as_unsafe"] = p["failed_counted_as_event"]["ci95"]
    pr = st["p_recontact"]
    p_recontact = {"p": pr["p"], "ci95": _interval(pr)}
    if "failed_counted_as_event" in pr:
        p_recontact["ci95_failed_as_unsafe"] = pr["failed_counted_as_event"]["ci95"]
    row |= {
        "ok": True,
        "runs": st["runs"],
        "failed_samples": st["failed"],
        "d_rel_m": d_rel,
        "p_unsafe": p_unsafe,
        "p_recontact": p_recontact,
    }
    row["p_events"] = _events(cfg, k, st, out)
    row["meets_target"] = None if target is None else meets(row, target)
    return row


def _events(
    cfg: SweepConfig, k: int, st: dict, out: Path | None, table: dict | None = None
) -> dict:
    """P(EVENT) of point k for each of the sweep's --event, by its method
    (table: the point's Monte Carlo samples, if the caller has them loaded)."""
    if not cfg.events:
        return {}
    from sepmj.uq import sweepevents
    from sepmj.uq.sweep import point_dir, point_scenario

    sc = point_scenario(out, cfg, k)
    res = {}
    for ev in sweepevents.parse_events(cfg.events, sc):
        if cfg.method == "fosm":
            res[ev.text] = sweepevents.fosm_probability(st, ev)
        else:
            p = sweepevents.mc_probability(point_dir(out, k), sc, ev, table)
            res[ev.text] = {"p": p["p"], "ci95": p["ci95"], "count": p.get("count")}
    return res


def _triple(o: dict) -> dict:
    """E - 3 sigma, E, E + 3 sigma and sigma of a stats.json entry (None where
    FOSM had no finite value at every point)."""
    return {key: o.get(key) for key in ("minus3sigma", "mean", "plus3sigma", "std")}


def _p_entry(p: dict) -> dict:
    """A probability row: p, its 95% interval (Monte Carlo), and the interval
    with failed samples counted as events."""
    e = {"p": p["p"], "ci95": _interval(p)}
    if "failed_counted_as_event" in p:
        e["ci95_failed_as_unsafe"] = p["failed_counted_as_event"]["ci95"]
    return e


def unsafe_event(pair: dict, name: str, t: str) -> str:
    """The event P(unsafe) of a vehicle pair at analysis time t ("0.8"):
    PAIR:MEASURE@T<safe, MEASURE the pair's safe_measure (d_rel or clearance).

    Args:
        pair: the pair's stats.json "pairs" entry.
        name: the pair, "A-B".
    """
    return f"{name}:{pair['safe_measure']}@{t}<safe"


def _vehicle_row(
    cfg: SweepConfig, k: int, st: dict, target: float | None, out: Path, row: dict
) -> dict:
    """The sweep row of a vehicle's point, pair by pair (module docstring)."""
    from sepmj.uq import quantities, store, sweepevents, uncertainty
    from sepmj.uq.sweep import point_dir, point_scenario

    sc = point_scenario(out, cfg, k)
    paths = [q.path for q in uncertainty.resolve(sc)]
    table = store.load_samples(point_dir(out, k)) if cfg.method == "mc" else None
    times = [f"{t:g}" for t in st["analysis_times_s"]]

    def prob(text: str) -> dict:
        ev = quantities.parse_event(text, sc, paths)
        if cfg.method == "fosm":
            return {"p": sweepevents.fosm_probability(st, ev)["p"], "ci95": None}
        return _p_entry(sweepevents.mc_probability(point_dir(out, k), sc, ev, table))

    pairs = {}
    for name, e in st["pairs"].items():
        pairs[name] = {
            "safe_measure": e["safe_measure"],
            "safe_distance_m": e["safe_distance_m"],
            "d_rel_m": {t: _triple(e["d_rel_m"][t]) for t in times},
            "clearance_m": {t: _triple(e["clearance_m"][t]) for t in times},
            "min_clearance_m": _triple(e["min_clearance_m"]),
            "p_unsafe": {t: prob(unsafe_event(e, name, t)) for t in times},
            "p_recontact": _p_entry(e["p_recontact"]),
        }
    row |= {
        "ok": True,
        "runs": st["runs"],
        "failed_samples": st["failed"],
        "pairs": pairs,
        "p_recontact": _p_entry(st["p_recontact"]),
    }
    row["p_events"] = _events(cfg, k, st, out, table)
    row["meets_target"] = None if target is None else meets(row, target)
    return row


def _bound(p: dict) -> float | None:
    """The value a requirement is checked against: the 95% upper bound with
    failures counted as unsafe (Monte Carlo), else the estimate (FOSM)."""
    if "ci95_failed_as_unsafe" in p:
        return p["ci95_failed_as_unsafe"][1]
    return p["p"]


def meets(row: dict, target: float) -> bool:
    """Whether a point meets P <= target for P(d_rel < safe) at every critical
    time and for P(recontact) (see TARGET_CRITERION)."""
    if "pairs" in row:  # a vehicle: every pair's P(unsafe) at every analysis time
        ps = [p for e in row["pairs"].values() for p in e["p_unsafe"].values()]
        ps.append(row["p_recontact"])  # of any pair
    else:
        ps = [*row["p_unsafe"].values(), row["p_recontact"]]
    return all(_bound(p) is not None and _bound(p) <= target for p in ps)


TARGET_CRITERION = (
    "P(d_rel < safe distance) at every critical time and P(recontact) are each <= target; "
    "Monte Carlo checks the Clopper-Pearson 95% upper bound with failed samples counted "
    "as unsafe (the requirement is shown at 95% confidence), FOSM its normal estimate"
)
TARGET_CRITERION_VEHICLE = (
    "for every listed pair, P(PAIR:MEASURE@T < its safe distance) at every analysis time "
    "(MEASURE the pair's safe_measure), and P(recontact of any pair), are each <= target; "
    "Monte Carlo checks the Clopper-Pearson 95% upper bound with failed samples counted "
    "as unsafe (the requirement is shown at 95% confidence), FOSM its normal estimate"
)


def summarize(out: Path, stats: list[dict], target: float | None) -> dict:
    """sweep.json content: the grid, one row per point and the target's verdict."""
    cfg = SweepConfig.load(out)
    rows = [point_row(cfg, k, st, target, out) for k, st in enumerate(stats)]
    good = next((st for st in stats if "error" not in st), None)
    vehicle = good is not None and good.get("format") == "vehicle"
    head = {}
    if vehicle:  # the events as parsed ("recontact" reads any:recontact)
        ok = next(r for r in rows if r["ok"])
        head = {"format": "vehicle", "pairs": list(good["pairs"]), "events": list(ok["p_events"]),
                "times_relative_to": good.get("times_relative_to", "run")}  # fmt: skip
    return head | {
        "method": cfg.method,
        "scenario": good["scenario"] if good else None,
        "grid": [asdict(a) for a in cfg.axes],
        "overrides": list(cfg.overrides),
        "runs_per_point": cfg.runs,
        "seed": cfg.seed,
        "analysis_times_s": good["analysis_times_s"] if good else None,
        "p_basis": (
            "normal law of the FOSM mean and sigma"
            if cfg.method == "fosm"
            else "sample proportion among good samples, Clopper-Pearson 95% interval"
        ),
        "target": None
        if target is None
        else {
            "p": target,
            "criterion": TARGET_CRITERION_VEHICLE if vehicle else TARGET_CRITERION,
            "meeting": [r["point"] for r in rows if r["meets_target"]],
        },
        "points": rows,
    }


def _fmt(x) -> str:
    if x is None:
        return ""
    if isinstance(x, bool):
        return str(int(x))
    return repr(x) if isinstance(x, float) else str(x)  # shortest exact form


def csv_text(result: dict) -> str:
    """sweep.csv: one line per grid point (floats in their shortest exact form)."""
    if result.get("format") == "vehicle":
        return _vehicle_csv(result)
    keys = [a["key"] for a in result["grid"]]
    times = [f"{t:g}" for t in result["analysis_times_s"] or []]
    head = ["point", *keys]
    for t in times:
        head += [f"d_rel_{s}@{t}" for s in ("minus3sigma", "mean", "plus3sigma")]
        head += [f"p_unsafe@{t}", f"p_unsafe_lo95@{t}", f"p_unsafe_hi95@{t}"]
    head += ["p_recontact", "p_recontact_lo95", "p_recontact_hi95", "failed_samples"]
    head += ["meets_target", "error"]
    lines = [",".join(head)]
    for r in result["points"]:
        row = [_fmt(r["point"]), *(_fmt(r["values"][k]) for k in keys)]
        for t in times:
            if not r["ok"]:
                row += [""] * 6
                continue
            d, p = r["d_rel_m"][t], r["p_unsafe"][t]
            row += [_fmt(d[s]) for s in ("minus3sigma", "mean", "plus3sigma")]
            ci = p["ci95"] or [None, None]
            row += [_fmt(p["p"]), _fmt(ci[0]), _fmt(ci[1])]
        if r["ok"]:
            pr = r["p_recontact"]
            ci = pr["ci95"] or [None, None]
            row += [_fmt(pr["p"]), _fmt(ci[0]), _fmt(ci[1]), _fmt(r["failed_samples"])]
        else:
            row += [""] * 4
        row.append(_fmt(r["meets_target"]))
        row.append('"' + r.get("error", "").replace('"', "'") + '"' if not r["ok"] else "")
        lines.append(",".join(row))
    return "\n".join(lines) + "\n"


def _p_cells(p: dict | None) -> list[str]:
    if p is None:
        return [""] * 3
    ci = p["ci95"] or [None, None]
    return [_fmt(p["p"]), _fmt(ci[0]), _fmt(ci[1])]


_SIDES = ("minus3sigma", "mean", "plus3sigma")


def vehicle_csv_header(result: dict) -> list[str]:
    """The columns of a vehicle's sweep.csv: the grid keys, then per pair and
    output "PAIR:OUTPUT", then any:p_recontact and one p:EVENT per --event."""
    keys = [a["key"] for a in result["grid"]]
    times = [f"{t:g}" for t in result["analysis_times_s"] or []]
    events = result["events"]
    head = ["point", *keys]
    for pair in result["pairs"]:
        for t in times:
            for out in ("d_rel", "clearance"):
                head += [f"{pair}:{out}_{s}@{t}" for s in _SIDES]
            head += [f"{pair}:p_unsafe{s}@{t}" for s in ("", "_lo95", "_hi95")]
        head += [f"{pair}:min_clearance_{s}" for s in _SIDES]
        head += [f"{pair}:p_recontact{s}" for s in ("", "_lo95", "_hi95")]
    head += ["any:p_recontact", "any:p_recontact_lo95", "any:p_recontact_hi95"]
    for ev in events:
        head += [f"p:{ev}", f"p_lo95:{ev}", f"p_hi95:{ev}"]
    return [*head, "failed_samples", "meets_target", "error"]


def _vehicle_csv(result: dict) -> str:
    """A vehicle's sweep.csv (`vehicle_csv_header`): one line per grid point."""
    keys = [a["key"] for a in result["grid"]]
    times = [f"{t:g}" for t in result["analysis_times_s"] or []]
    head = vehicle_csv_header(result)
    lines = [",".join(head)]
    for r in result["points"]:
        row = [_fmt(r["point"]), *(_fmt(r["values"][k]) for k in keys)]
        if not r["ok"]:
            row += [""] * (len(head) - len(row) - 3)
            row += ["", "", '"' + r.get("error", "").replace('"', "'") + '"']
            lines.append(",".join(row))
            continue
        for pair in result["pairs"]:
            e = r["pairs"][pair]
            for t in times:
                for out in ("d_rel_m", "clearance_m"):
                    row += [_fmt(e[out][t][s]) for s in _SIDES]
                row += _p_cells(e["p_unsafe"][t])
            row += [_fmt(e["min_clearance_m"][s]) for s in _SIDES]
            row += _p_cells(e["p_recontact"])
        row += _p_cells(r["p_recontact"])
        for ev in result["events"]:
            row += _p_cells(r["p_events"].get(ev))
        row += [_fmt(r["failed_samples"]), _fmt(r["meets_target"]), ""]
        lines.append(",".join(row))
    return "\n".join(lines) + "\n"


def write_outputs(out: Path, result: dict) -> list[Path]:
    """Write sweep.json and sweep.csv, each atomically (the figure is the caller's)."""
    atomic_write_text(out / RESULT_JSON, json.dumps(result, indent=2) + "\n")
    atomic_write_text(out / RESULT_CSV, csv_text(result))
    return [out / RESULT_JSON, out / RESULT_CSV]
