"""The table of a finished sweep: one row per grid point, the target's verdict,
sweep.json and sweep.csv (the figure is drawn by `sepmj.views.sweepplots`)."""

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


def _events(cfg: SweepConfig, k: int, st: dict, out: Path | None) -> dict:
    """P(EVENT) of point k for each of the sweep's --event, by its method."""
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
            p = sweepevents.mc_probability(point_dir(out, k), sc, ev)
            res[ev.text] = {"p": p["p"], "ci95": p["ci95"], "count": p.get("count")}
    return res


def _bound(p: dict) -> float | None:
    """The value a requirement is checked against: the 95% upper bound with
    failures counted as unsafe (Monte Carlo), else the estimate (FOSM)."""
    if "ci95_failed_as_unsafe" in p:
        return p["ci95_failed_as_unsafe"][1]
    return p["p"]


def meets(row: dict, target: float) -> bool:
    """Whether a point meets P <= target for P(d_rel < safe) at every critical
    time and for P(recontact) (see TARGET_CRITERION)."""
    ps = [*row["p_unsafe"].values(), row["p_recontact"]]
    return all(_bound(p) is not None and _bound(p) <= target for p in ps)


TARGET_CRITERION = (
    "P(d_rel < safe distance) at every critical time and P(recontact) are each <= target; "
    "Monte Carlo checks the Clopper-Pearson 95% upper bound with failed samples counted "
    "as unsafe (the requirement is shown at 95% confidence), FOSM its normal estimate"
)


def summarize(out: Path, stats: list[dict], target: float | None) -> dict:
    """sweep.json content: the grid, one row per point and the target's verdict."""
    cfg = SweepConfig.load(out)
    rows = [point_row(cfg, k, st, target, out) for k, st in enumerate(stats)]
    good = next((st for st in stats if "error" not in st), None)
    return {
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
            "criterion": TARGET_CRITERION,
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


def write_outputs(out: Path, result: dict) -> list[Path]:
    """Write sweep.json and sweep.csv, each atomically (the figure is the caller's)."""
    atomic_write_text(out / RESULT_JSON, json.dumps(result, indent=2) + "\n")
    atomic_write_text(out / RESULT_CSV, csv_text(result))
    return [out / RESULT_JSON, out / RESULT_CSV]
