"""FOSM against Monte Carlo for a vehicle scenario, pair by pair (`sepmj compare`).

The vehicle's stats.json (`sepmj.uq.vehicle.run_fosm`, `sepmj.uq.vmcstats`) hold,
per listed pair "A-B", the moments of d_rel and clearance at each analysis time
and of min_clearance, d_rel_end, clearance_end and t_reach@safe, and
P(recontact). The comparison sets the two methods side by side under the
pairs' own names: E - 3 sigma / E / E + 3 sigma of each output, their
differences, FOSM's second-order term against the Monte Carlo skew, P(recontact)
per pair and of any pair, and FOSM's importance factors of each pair's safe
measure. A vehicle's [reference], if declared, is named (label and source);
its values (the paper format's outputs) name no pair and are not placed in rows.
"""

from __future__ import annotations

from sepmj.core.errors import SepmjError

# Each pair's outputs compared: (stats.json key, at each analysis time?), all in m
# but t_reach_safe_s.
_AT = ("d_rel_m", "clearance_m")
_PLAIN = ("min_clearance_m", "d_rel_end_m", "clearance_end_m", "t_reach_safe_s")


def _trip(o: dict) -> list[float | None]:
    return [o.get("minus3sigma"), o.get("mean"), o.get("plus3sigma")]


def _pct(a: float | None, b: float | None) -> float | None:
    """Difference of a from b in % of b; None where either is missing or b is 0."""
    if a is None or b is None or b == 0:
        return None
    return 100.0 * (a - b) / b


def _row(f: dict, m: dict) -> dict:
    """One output's FOSM and Monte Carlo entries side by side."""
    med = (m.get("percentiles") or {}).get("p50")
    return {
        "fosm": _trip(f),
        "mc": _trip(m),
        "mean_diff_pct": _pct(f.get("mean"), m.get("mean")),
        "std_diff_pct": _pct(f.get("std"), m.get("std")),
        "fosm_second_order_term": f.get("second_order_term"),
        "mc_skew_hint": None if med is None or m.get("mean") is None else med - m["mean"],
    }


def compare(fosm: dict, mc: dict, dispersions: list[dict]) -> dict:
    """comparison.json content of a vehicle's FOSM and Monte Carlo campaigns.

    Args:
        fosm, mc: the two stats.json contents (format "vehicle").
        dispersions: the dispersion table (`sepmj.views.report.dispersions`).

    Returns:
        {"format": "vehicle", "scenario", "reference", "dispersions",
        "analysis_times_s", "pairs": {PAIR: {"a", "b", "safe_measure",
        "safe_distance_m", "outputs": {"d_rel_m@T" | "min_clearance_m" | ...:
        row}, "p_recontact_fosm", "p_recontact_mc"}}, "p_recontact_fosm",
        "p_recontact_mc", "mc_runs", "mc_failed"}; outputs in m (t_reach_safe_s
        in s), differences in % of the Monte Carlo value.

    Raises:
        SepmjError: the campaigns are not both a vehicle's, are of different
            scenarios, or list different pairs.
    """
    if (fosm.get("format") == "vehicle") != (mc.get("format") == "vehicle"):
        which = "FOSM_DIR" if fosm.get("format") == "vehicle" else "MC_DIR"
        raise SepmjError(
            f"compare: only {which} is a vehicle scenario's campaign; compare a FOSM and a "
            "Monte Carlo directory of the same scenario"
        )
    if fosm["scenario"] != mc["scenario"] or list(fosm["pairs"]) != list(mc["pairs"]):
        raise SepmjError(
            f"compare: FOSM_DIR is of vehicle '{fosm['scenario']}' (pairs "
            f"{', '.join(fosm['pairs'])}) and MC_DIR of '{mc['scenario']}' (pairs "
            f"{', '.join(mc['pairs'])}); compare campaigns of the same vehicle"
        )
    ref = mc.get("reference") or fosm.get("reference")
    times = [f"{x:g}" for x in fosm["analysis_times_s"]]
    pairs = {}
    for name, f in fosm["pairs"].items():
        m = mc["pairs"][name]
        outputs = {}
        for key in _AT:
            for t in times:
                if t in f[key] and t in m[key]:
                    outputs[f"{key}@{t}"] = _row(f[key][t], m[key][t])
        for key in _PLAIN:
            outputs[key] = _row(f[key], m[key])
        pairs[name] = {
            "a": f["a"],
            "b": f["b"],
            "safe_measure": f["safe_measure"],
            "safe_distance_m": f["safe_distance_m"],
            "outputs": outputs,
            "p_recontact_fosm": f["p_recontact"]["p"],
            "p_recontact_mc": m["p_recontact"],
        }
    return {
        "format": "vehicle",
        "scenario": mc["scenario"],
        "reference": None if not ref else {k: ref[k] for k in ("label", "source")},
        "dispersions": dispersions,
        "analysis_times_s": fosm["analysis_times_s"],
        "times_relative_to": mc.get("times_relative_to", "run"),
        "pairs": pairs,
        "p_recontact_fosm": fosm["p_recontact"]["p"],
        "p_recontact_mc": mc["p_recontact"],
        "mc_runs": mc["runs"],
        "mc_failed": mc["failed"],
    }


def _n(x, fmt: str = ".3f") -> str:
    """x formatted ("+.2f%": a percentage, x in %), or "–" where it is None."""
    if x is None:
        return "–"
    return format(x, fmt[:-1]) + "%" if fmt.endswith("%") else format(x, fmt)


def _fmt3(t) -> str:
    return " / ".join(_n(v) for v in t)


def _ci(p: dict) -> str:
    ci = p.get("ci95")
    return "(no interval: no event)" if ci is None else f"[{ci[0]:.3g}, {ci[1]:.3g}]"


def _p_mc(p: dict) -> str:
    if p.get("p") is None:
        return "–"
    count = f" ({p['count']}/{p['n']})" if "count" in p else ""
    return f"{p['p']:.3g} {_ci(p)}{count}"


def markdown(
    c: dict,
    fosm: dict,
    mc: dict,
    figures: list[str],
    dispersion_rows: list[str],
    reliability_rows: list[str],
) -> str:
    """report.md of a vehicle: per pair, the methods side by side (`compare`).

    Args:
        dispersion_rows: markdown of the dispersion table
            (`sepmj.views.report.dispersion_rows`).
        reliability_rows: markdown rows of `sepmj reliability` results (may be empty).
    """
    L = [
        "# sepmj uncertainty report: FOSM (Eq. 7.1) against Monte Carlo, "
        f"vehicle `{c['scenario']}`",
        "",
        f"Vehicle `{c['scenario']}`, pairs {', '.join(f'`{p}`' for p in c['pairs'])}. "
        f"Monte Carlo: {mc['runs']} runs, seed {mc['seed']}, {mc['failed']} failed. FOSM: "
        f"{fosm['runs']} runs (2P + 1, step {fosm['step_sigma']:g} sigma). Times are after "
        "separation (the first release).",
    ]
    ref = c["reference"]
    if ref:
        L += ["", f"The scenario declares a reference ({ref['label']}: {ref['source']}); its "
              "values name no pair, so they are not set beside these rows."]  # fmt: skip
    L += [""] + list(dispersion_rows)
    times = [f"{t:g}" for t in c["analysis_times_s"]]
    for name, e in c["pairs"].items():
        L += [
            "",
            f"## Pair `{name}` ({e['a']} and {e['b']})",
            "",
            f"Safe distance {e['safe_distance_m']:g} m on {e['safe_measure']}. "
            "E − 3σ / E / E + 3σ in m (t_reach@safe in s); differences in % of Monte Carlo; "
            "FOSM's second-order term (Eq. 7.1) beside the Monte Carlo median − mean (skew).",
            "",
            "| output | FOSM | MC | mean: FOSM vs MC | σ: FOSM vs MC | FOSM 2nd-order term "
            "| MC median − mean |",
            "|---|---|---|---|---|---|---|",
        ]
        for key, r in e["outputs"].items():
            q = key.replace("_m@", "@").removesuffix("_m").removesuffix("_s")
            q = "t_reach@safe" if q == "t_reach_safe" else q
            L.append(
                f"| `{name}:{q}` | {_fmt3(r['fosm'])} | {_fmt3(r['mc'])} | "
                f"{_n(r['mean_diff_pct'], '+.2f%')} | {_n(r['std_diff_pct'], '+.2f%')} | "
                f"{_n(r['fosm_second_order_term'], '+.3f')} | {_n(r['mc_skew_hint'], '+.3f')} |"
            )
        L += [
            "",
            f"P(`{name}:recontact`): FOSM normal {_n(e['p_recontact_fosm'], '.3g')}, "
            f"MC {_p_mc(e['p_recontact_mc'])}.",
        ]
    L += [
        "",
        "## P(recontact of any pair)",
        "",
        f"FOSM (normal law of any:min_clearance): {_n(c['p_recontact_fosm'], '.3g')}; "
        f"MC: {_p_mc(c['p_recontact_mc'])}.",
    ]
    cols = [f"`{n}:{e['safe_measure']}@{t}`" for n, e in c["pairs"].items() for t in times]
    L += [
        "",
        "## Importance factors of each pair's safe measure (FOSM)",
        "",
        "| parameter | " + " | ".join(cols) + " |",
        "|---|" + "---|" * len(cols),
    ]
    for q in fosm["parameters"]:
        row = []
        for n, e in c["pairs"].items():
            key = "d_rel_m" if e["safe_measure"] == "d_rel" else "clearance_m"
            for t in times:
                imp = fosm["pairs"][n][key][t].get("importance")
                row.append("–" if imp is None else f"{imp[q['path']]:.3f}")
        L.append(f"| {q['label']} | " + " | ".join(row) + " |")
    L += list(reliability_rows)
    if figures:
        L += ["", "## Figures", ""] + [f"![{f}]({f})" for f in figures]
    return "\n".join(L) + "\n"
