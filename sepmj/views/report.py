"""FOSM against Monte Carlo, side by side with the paper (Tables 3, 4, 5)."""

from __future__ import annotations

import json
from pathlib import Path

from sepmj.core.errors import SepmjError

# The paper's own numbers (E - 3 sigma, E, E + 3 sigma).
PAPER_TABLE3 = {
    "rel_x_m": (17.4, 26.2, 35.0),
    "rel_y_m": (-1.2, 2.50, 6.3),
    "rel_z_m": (13.7, 19.3, 24.9),
}
PAPER_TABLE4 = {"0.6": (22.2, 32.64, 43.40), "3": (43.0, 63.4, 83.8)}  # FOSM
PAPER_TABLE5 = {"0.6": (22.10, 33.89, 45.50), "3": (43.50, 64.40, 85.30)}  # MC
PAPER_AGREEMENT = {"0.6": {"mean_pct": 2.0, "std_pct": 3.0}, "3": {"mean_pct": 3.5, "std_pct": 5.0}}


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


def compare(fosm: dict, mc: dict) -> dict:
    """Side-by-side numbers; keys are analysis times as in stats.json."""
    if fosm.get("method") != "fosm" or mc.get("method") != "mc":
        raise SepmjError("compare needs a FOSM directory then a Monte Carlo directory")
    out = {"times": {}, "table3": {}}
    for key in fosm["outputs"]["d_rel_m"]:
        if key not in mc["outputs"]["d_rel_m"]:
            continue
        f, m = fosm["outputs"]["d_rel_m"][key], mc["outputs"]["d_rel_m"][key]
        out["times"][key] = {
            "fosm": _trip(f),
            "mc": _trip(m),
            "mean_diff_pct": _pct(f["mean"], m["mean"]),
            "std_diff_pct": _pct(f["std"], m["std"]),
            "fosm_second_order_term_m": f["second_order_term"],
            "mc_skew_hint_m": m["percentiles"]["p50"] - m["mean"],
            "paper_fosm": PAPER_TABLE4.get(key),
            "paper_mc": PAPER_TABLE5.get(key),
            "paper_agreement": PAPER_AGREEMENT.get(key),
            "p_unsafe_fosm": fosm["p_unsafe"][key]["p"],
            "p_unsafe_mc": mc["p_unsafe"][key],
        }
    first = next(iter(fosm["outputs"]["rel_x_m"]))
    for name in ("rel_x_m", "rel_y_m", "rel_z_m"):
        out["table3"][name] = {
            "fosm": _trip(fosm["outputs"][name][first]),
            "mc": _trip(mc["outputs"][name][first]),
            "paper": PAPER_TABLE3[name],
        }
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


def markdown(
    c: dict, fosm: dict, mc: dict, figures: list[str], reliability: list[dict] = ()
) -> str:
    """report.md text."""
    first = next(iter(c["times"]))
    L = ["# sepmj uncertainty report: FOSM (Eq. 7.1) against Monte Carlo", ""]
    L.append(
        f"Scenario `{mc['scenario']}`. Monte Carlo: {mc['runs']} runs, seed {mc['seed']}, "
        f"{mc['failed']} failed. FOSM: {fosm['runs']} runs (2P + 1, step "
        f"{fosm['step_sigma']:g} sigma). Times are after separation (clamp release)."
    )
    L += [
        "",
        "## Relative distance at the critical times (paper Tables 4 and 5)",
        "",
        "E − 3σ / E / E + 3σ, m.",
        "",
        "| t | FOSM (ours) | MC (ours) | FOSM (paper, Table 4) | MC (paper, Table 5) |",
        "|---|---|---|---|---|",
    ]
    for key, v in c["times"].items():
        pf = _fmt3(v["paper_fosm"]) if v["paper_fosm"] else "–"
        pm = _fmt3(v["paper_mc"]) if v["paper_mc"] else "–"
        L.append(f"| +{key} s | {_fmt3(v['fosm'])} | {_fmt3(v['mc'])} | {pf} | {pm} |")
    L += [
        "",
        "## Agreement between the methods",
        "",
        "| t | mean: FOSM vs MC | σ: FOSM vs MC | paper's mean diff | paper's σ diff |",
        "|---|---|---|---|---|",
    ]
    for key, v in c["times"].items():
        pa = v["paper_agreement"] or {}
        L.append(
            f"| +{key} s | {v['mean_diff_pct']:+.2f}% | {v['std_diff_pct']:+.2f}% | "
            f"{pa.get('mean_pct', '–')}% | {pa.get('std_pct', '–')}% |"
        )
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
    L += [
        "",
        f"## Relative position at +{first} s, parachute inflation (paper Table 3)",
        "",
        "| | FOSM (ours) | MC (ours) | paper |",
        "|---|---|---|---|",
    ]
    for name, v in c["table3"].items():
        L.append(f"| {name[4]} [m] | {_fmt3(v['fosm'])} | {_fmt3(v['mc'])} | {_fmt3(v['paper'])} |")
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
