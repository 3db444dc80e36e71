"""FOSM against Monte Carlo, side by side with the scenario's reference, if any.

A scenario that declares a `[reference]` (the packaged paper case: the paper's
Tables 3, 4 and 5) gets its values beside ours, labelled with its label and
tables; any other scenario gets the same report under its own name, with no
reference rows (a vehicle's report, pair by pair, is `sepmj.views.vreport`).
The dispersion table (each parameter's law, nominal, sigma or
bounds and source) comes first: a review needs the inputs too. Both the
reference and the dispersions come from the campaigns' stats.json.
"""

from __future__ import annotations

import json
from pathlib import Path

from sepmj.core.errors import SepmjError


def _load(d: Path, name: str, made_by: str) -> dict:
    """The JSON result `name` of directory d, or a SepmjError saying what made it."""
    p = Path(d) / name
    try:
        return json.loads(p.read_text())
    except FileNotFoundError:
        raise SepmjError(f"{d} has no {name}: run {made_by} there") from None
    except (OSError, json.JSONDecodeError) as e:
        raise SepmjError(f"cannot read {p}: {e}") from None


def load_stats(d: Path) -> dict:
    """A `sepmj fosm` or `sepmj mc` directory's stats.json."""
    return _load(d, "stats.json", "`sepmj fosm` or `sepmj mc`")


def _trip(o: dict) -> tuple[float, float, float]:
    return o["minus3sigma"], o["mean"], o["plus3sigma"]


def _fmt3(t) -> str:
    return " / ".join(f"{v:.2f}" for v in t)


def _pct(a: float, b: float) -> float:
    """Difference of a from b in % of b."""
    return 100.0 * (a - b) / b


def _key(keys, t: float) -> str | None:
    """The stats.json time key ("0.6", "3") of time t, s, or None."""
    return next((k for k in keys if abs(float(k) - t) <= 1e-9), None)


def _reference(fosm: dict, mc: dict) -> dict | None:
    """The campaigns' reference (both come from one scenario), or None."""
    ref = mc.get("reference") or fosm.get("reference")
    return ref or None


def _ref_value(ref: dict | None, output: str, key: str, method: str) -> dict | None:
    for v in (ref or {}).get("values", ()):
        if v["output"] == output and v["method"] == method:
            if _key([key], v["time_after_release_s"]) is not None:
                return v
    return None


def dispersions(fosm: dict, mc: dict) -> list[dict]:
    """The dispersion table of the campaigns (stats.json "dispersions"; from
    "parameters", without sources, for a directory written before it existed)."""
    rows = mc.get("dispersions") or fosm.get("dispersions")
    if rows:
        return rows
    return [
        {**{k: q[k] for k in ("path", "label", "law", "nominal", "sigma")}, "lo": None,
         "hi": None, "spread": "", "source": ""}
        for q in mc.get("parameters", ())
    ]  # fmt: skip


def compare(fosm: dict, mc: dict) -> dict:
    """Side-by-side numbers; keys are analysis times as in stats.json.

    reference_* entries are the scenario's reference values (None where it
    declares none); "reference" is its label and source, or None.
    """
    if fosm.get("method") != "fosm" or mc.get("method") != "mc":
        raise SepmjError("compare needs a FOSM directory then a Monte Carlo directory")
    if "vehicle" in (fosm.get("format"), mc.get("format")):  # per pair, the pairs' names
        from sepmj.views import vreport

        return vreport.compare(fosm, mc, dispersions(fosm, mc))
    ref = _reference(fosm, mc)
    out = {
        "scenario": mc["scenario"],
        "reference": None if ref is None else {k: ref[k] for k in ("label", "source")},
        "dispersions": dispersions(fosm, mc),
        "times": {},
    }
    for key in fosm["outputs"]["d_rel_m"]:
        if key not in mc["outputs"]["d_rel_m"]:
            continue
        f, m = fosm["outputs"]["d_rel_m"][key], mc["outputs"]["d_rel_m"][key]
        agree = next(
            (a for a in (ref or {}).get("agreement", ())
             if _key([key], a["time_after_release_s"]) is not None),
            None,
        )  # fmt: skip
        rf, rm = (_ref_value(ref, "d_rel_m", key, x) for x in ("fosm", "mc"))
        out["times"][key] = {
            "fosm": _trip(f),
            "mc": _trip(m),
            "mean_diff_pct": _pct(f["mean"], m["mean"]),
            "std_diff_pct": _pct(f["std"], m["std"]),
            "fosm_second_order_term_m": f["second_order_term"],
            "mc_skew_hint_m": m["percentiles"]["p50"] - m["mean"],
            "reference_fosm": rf,
            "reference_mc": rm,
            "reference_agreement": (
                None if agree is None else {k: agree[k] for k in ("mean_pct", "std_pct")}
            ),
            "p_unsafe_fosm": fosm["p_unsafe"][key]["p"],
            "p_unsafe_mc": mc["p_unsafe"][key],
        }
    keys = list(fosm["outputs"]["rel_x_m"])
    ref_pos = [v for v in (ref or {}).get("values", ()) if v["output"].startswith("rel_")]
    at = _key(keys, ref_pos[0]["time_after_release_s"]) if ref_pos else None
    at = at or keys[0]
    rows = {}
    for name in ("rel_x_m", "rel_y_m", "rel_z_m"):
        rows[name] = {
            "fosm": _trip(fosm["outputs"][name][at]),
            "mc": _trip(mc["outputs"][name][at]),
            "reference": _ref_value(ref, name, at, ""),
        }
    out["relative_position"] = {"time": at, "rows": rows}
    out["p_recontact_mc"] = mc["p_recontact"]
    out["mc_runs"], out["mc_failed"] = mc["runs"], mc["failed"]
    return out


def load_reliability(d: Path) -> dict:
    """A `sepmj reliability` directory's reliability.json."""
    return _load(d, "reliability.json", "`sepmj reliability`")


def reliability_rows(results: list[dict]) -> list[str]:
    """Markdown rows of rare-event results beside the Monte Carlo ones."""
    L = [
        "",
        "## Rare-event probabilities (`sepmj reliability`)",
        "",
        "| event | method | P | 95% CI | CoV | beta | runs | failed |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in results:
        ci = "-" if r.get("ci95") is None else f"[{r['ci95'][0]:.3g}, {r['ci95'][1]:.3g}]"
        cov = "-" if r.get("cov") is None else f"{r['cov']:.3f}"
        beta = "-" if r.get("beta") is None else f"{r['beta']:.3f}"
        p = "-" if r.get("p") is None else f"{r['p']:.4g}"
        L.append(f"| {r['event']} | {r['method'].upper()} | {p} | {ci} | {cov} | {beta} | "
                 f"{r['runs']} | {r['failed']} |")  # fmt: skip
    return L


def _tables(vals) -> str:
    """ "Tables 4 and 5" / "Table 3" of reference values (those that say)."""
    t = list(dict.fromkeys(v["table"] for v in vals if v and v["table"]))
    if not t:
        return ""
    nums = [x.removeprefix("Table ").strip() for x in t]
    if all(x != y for x, y in zip(t, nums, strict=True)):
        return ("Table " if len(t) == 1 else "Tables ") + " and ".join(nums)
    return " and ".join(t)


def _num(x) -> str:
    return "–" if x is None else f"{x:.6g}"


def dispersion_rows(rows: list[dict]) -> list[str]:
    """Markdown of the dispersion table: one row per dispersed parameter."""
    L = [
        "## Dispersed inputs",
        "",
        "Nominal and σ in the parameter's units (the unit ends its path); bounds "
        "where the law has them.",
        "",
        "| parameter | path | law | nominal | σ | bounds | spread (declared) | source |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        bounds = (
            "–" if r["lo"] is None and r["hi"] is None else f"[{_num(r['lo'])}, {_num(r['hi'])}]"
        )
        L.append(
            f"| {r['label']} | `{r['path']}` | {r['law']} | {_num(r['nominal'])} | "
            f"{_num(r['sigma'])} | {bounds} | {r['spread'] or '–'} | {r['source'] or '–'} |"
        )
    return L


def markdown(
    c: dict, fosm: dict, mc: dict, figures: list[str], reliability: list[dict] = ()
) -> str:
    """report.md text: reference rows and captions only where c["reference"] is set
    (a vehicle's comparison: `sepmj.views.vreport.markdown`, per pair)."""
    if c.get("format") == "vehicle":
        from sepmj.views import vreport

        rows = reliability_rows(list(reliability)) if reliability else []
        return vreport.markdown(c, fosm, mc, figures, dispersion_rows(c["dispersions"]), rows)
    ref = c.get("reference")
    lab = ref["label"] if ref else ""
    ours = " (ours)" if ref else ""
    L = [f"# sepmj uncertainty report: FOSM (Eq. 7.1) against Monte Carlo, `{c['scenario']}`", ""]
    L.append(
        f"Scenario `{mc['scenario']}`. Monte Carlo: {mc['runs']} runs, seed {mc['seed']}, "
        f"{mc['failed']} failed. FOSM: {fosm['runs']} runs (2P + 1, step "
        f"{fosm['step_sigma']:g} sigma). Times are after separation (clamp release)."
    )
    if ref:
        L += ["", f"Reference values ({lab}): {ref['source']}."]
    L += [""] + dispersion_rows(c["dispersions"])
    tv = c["times"].values()
    has_f = any(v["reference_fosm"] for v in tv)
    has_m = any(v["reference_mc"] for v in tv)
    tabs = _tables([v["reference_fosm"] for v in tv] + [v["reference_mc"] for v in tv])
    head = f" ({lab} {tabs})" if tabs else (f" ({lab})" if has_f or has_m else "")
    cols = ["t", f"FOSM{ours}", f"MC{ours}"]
    if has_f:
        cols.append(f"FOSM ({lab}, {_tables([v['reference_fosm'] for v in tv]) or 'reference'})")
    if has_m:
        cols.append(f"MC ({lab}, {_tables([v['reference_mc'] for v in tv]) or 'reference'})")
    L += [
        "",
        f"## Relative distance at the critical times{head}",
        "",
        "E − 3σ / E / E + 3σ, m.",
        "",
        "| " + " | ".join(cols) + " |",
        "|" + "---|" * len(cols),
    ]
    for key, v in c["times"].items():
        row = [f"+{key} s", _fmt3(v["fosm"]), _fmt3(v["mc"])]
        for has, r in ((has_f, v["reference_fosm"]), (has_m, v["reference_mc"])):
            if has:
                row.append(_fmt3(r["values"]) if r else "–")
        L.append("| " + " | ".join(row) + " |")
    has_a = any(v["reference_agreement"] for v in tv)
    cols = ["t", "mean: FOSM vs MC", "σ: FOSM vs MC"]
    cols += [f"{lab}'s mean diff", f"{lab}'s σ diff"] if has_a else []
    L += ["", "## Agreement between the methods", "", "| " + " | ".join(cols) + " |"]
    L.append("|" + "---|" * len(cols))
    for key, v in c["times"].items():
        row = [f"+{key} s", f"{v['mean_diff_pct']:+.2f}%", f"{v['std_diff_pct']:+.2f}%"]
        if has_a:
            pa = v["reference_agreement"] or {}
            row += [f"{pa[k]}%" if k in pa else "–" for k in ("mean_pct", "std_pct")]
        L.append("| " + " | ".join(row) + " |")
    L += [
        "",
        "FOSM's mean is second order (Eq. 7.1: Φ(x̄) + ½ Σ var(xᵢ) ∂²Φ/∂xᵢ²). "
        "Its second-order term, and how far the Monte Carlo median sits from the "
        "Monte Carlo mean (a sign of skew that a first-order σ cannot see):",
        "",
        "| t | FOSM second-order term | MC median − mean |",
        "|---|---|---|",
    ]
    for key, v in c["times"].items():
        L.append(
            f"| +{key} s | {v['fosm_second_order_term_m']:+.3f} m | {v['mc_skew_hint_m']:+.3f} m |"
        )
    rp = c["relative_position"]
    refs = [r["reference"] for r in rp["rows"].values()]
    has_r = any(refs)
    event = next((r["event"] for r in refs if r and r["event"]), "")
    head = f"## Relative position at +{rp['time']} s" + (f", {event}" if event else "")
    if has_r:
        head += f" ({lab} {_tables(refs)})" if _tables(refs) else f" ({lab})"
    cols = ["", f"FOSM{ours}", f"MC{ours}"] + ([lab] if has_r else [])
    L += ["", head, "", "| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for name, v in rp["rows"].items():
        row = [f"{name[4]} [m]", _fmt3(v["fosm"]), _fmt3(v["mc"])]
        if has_r:
            row.append(_fmt3(v["reference"]["values"]) if v["reference"] else "–")
        L.append("| " + " | ".join(row) + " |")
    L += [
        "",
        "## Probabilities a design review needs",
        "",
        "| t | P(d_rel < safe), FOSM normal | P(d_rel < safe), MC [95% CI] |",
        "|---|---|---|",
    ]
    for key, v in c["times"].items():
        pm = v["p_unsafe_mc"]
        L.append(
            f"| +{key} s | {v['p_unsafe_fosm']:.3g} | {pm['p']:.3g} "
            f"{_ci(pm)} ({pm['count']}/{pm['n']}) |"
        )
    pr = c["p_recontact_mc"]
    L.append("")
    L.append(
        f"P(recontact) over the run, MC: {pr['p']:.3g} {_ci(pr)} ({pr['count']}/{pr['n']}, "
        f"{pr.get('ci_method', 'Clopper–Pearson 95%')})."
    )
    L += [
        "",
        "## Importance factors of d_rel (FOSM)",
        "",
        "| parameter | " + " | ".join(f"+{k} s" for k in c["times"]) + " |",
        "|---|" + "---|" * len(c["times"]),
    ]
    for q in fosm["parameters"]:
        row = [f"{fosm['outputs']['d_rel_m'][k]['importance'][q['path']]:.3f}" for k in c["times"]]
        L.append(f"| {q['label']} | " + " | ".join(row) + " |")
    if reliability:
        L += reliability_rows(list(reliability))
    if figures:
        L += ["", "## Figures", ""] + [f"![{f}]({f})" for f in figures]
    return "\n".join(L) + "\n"


def _ci(p: dict) -> str:
    """A probability's 95% interval as text; none where no sample saw the event
    in a randomized-QMC campaign (its replicate interval would be [0, 0])."""
    ci = p.get("ci95")
    return "(no interval: no event)" if ci is None else f"[{ci[0]:.3g}, {ci[1]:.3g}]"
