"""The campaign recording's summary panel: the campaign's numbers as Markdown."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sepmj.uq import uncertainty


def _fmt(x, spec: str = ".4g") -> str:
    return "–" if x is None or (isinstance(x, float) and not np.isfinite(x)) else format(x, spec)


def summary_markdown(
    st: dict,
    campaign_dir: Path,
    safe_m: float,
    params: list[uncertainty.Param],
    shown: np.ndarray,
    n_good: int,
    worst: dict | None,
) -> str:
    times = st["analysis_times_s"]
    lines = [
        f"# Monte Carlo campaign: {st.get('scenario', '')}",
        "",
        f"- directory: `{campaign_dir}`",
        f"- runs: {st['runs']}, failed: {st['failed']}, seed: {st['seed']}",
    ]
    disp = [q for q in params if q.path == "analysis.safe_distance_m"]
    if disp:
        lines.append(
            f"- safe distance: nominal {safe_m:g} m, dispersed (σ = {disp[0].sigma:.4g} m); "
            "P(d_rel < safe) compares each sample with its own draw; the plotted line is "
            "the nominal"
        )
    else:
        lines.append(f"- safe distance: {safe_m:g} m")
    lines += [
        "",
        "## d_rel at the analysis times",
        "",
        "Empirical percentiles (P0.135 and P99.865 bound the same probability as a normal "
        "law's E ± 3σ, without assuming one).",
        "",
        "| t [s] | n | mean [m] | std [m] | P0.135 [m] | median [m] | P99.865 [m] "
        "| P(d_rel < safe) [95 % CI] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for t in times:
        key = f"{t:g}"
        m = st["outputs"]["d_rel_m"].get(key, {})
        pct = m.get("percentiles", {})
        p = st.get("p_unsafe", {}).get(key, {})
        ci = p.get("ci95") or [None, None]
        lines.append(
            f"| {key} | {m.get('n', 0)} | {_fmt(m.get('mean'))} | {_fmt(m.get('std'))} "
            f"| {_fmt(pct.get('p0.135'))} | {_fmt(pct.get('p50'))} | {_fmt(pct.get('p99.865'))} "
            f"| {_fmt(p.get('p'))} [{_fmt(ci[0])}, {_fmt(ci[1])}] |"
        )
    pr = st.get("p_recontact")
    if pr:
        lines += ["", f"P(recontact) = {_fmt(pr.get('p'))} ({pr.get('count')} of {pr.get('n')})"]
    lines += ["", "## Min-clearance sample (the smallest clearance after the spring stroke)", ""]
    if worst is None:
        lines.append("none: every sample failed")
    else:
        lines += [
            f"- sample {worst['index']} (`worst/...`; replay with "
            f"`sepmj simulate --from {campaign_dir} --worst`)",
            f"- smallest clearance after the spring stroke: {_fmt(worst['min_clearance_m'])} m"
            + (
                f" at +{worst['min_clearance_t_s']:.3g} s"
                if np.isfinite(worst.get("min_clearance_t_s", np.nan))
                else ""
            ),
            "- re-run reproduces the stored outputs exactly: "
            + ("yes" if worst["reproduces"] else "NO"),
            "- inputs: " + ", ".join(f"`{k}` = {v:.6g}" for k, v in worst["inputs"].items()),
        ]
    lines += [
        "",
        "## Plotted curves",
        "",
        f"{len(shown)} of {n_good} good samples (`plots/trajectories`, chosen with "
        f"numpy default_rng({st['seed']})); the empirical P0.135, median and P99.865 "
        f"with their 95 % order-statistic intervals, and E, over all {n_good} "
        "(`plots/envelope/...`), on the 50 ms grid.",
        "",
    ]
    return "\n".join(lines)
