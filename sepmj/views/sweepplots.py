"""Figure of a design sweep (a consumer of results only): P(unsafe) over the grid
(a vehicle's: per pair)."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np

from sepmj.views.uqplots import _save  # also selects the Agg backend
from sepmj.views.vehicle import time_words

import matplotlib.pyplot as plt  # noqa: E402  isort: skip


def p_unsafe(path: Path, result: dict) -> Path:
    """P(d_rel < safe distance) against the grid key with the most values (the
    first such), one panel per critical time and one line per combination of
    the other keys; Monte Carlo points
    carry their 95% interval, and a target is drawn as a dashed line.

    On a vehicle (result "format" "vehicle") each panel has one line per pair
    and combination: the pair's P(MEASURE < its safe distance).

    Args:
        path: the PNG to write.
        result: sweep.json content (`sweep.summarize`).
    """
    vehicle = result.get("format") == "vehicle"
    # (label, the row's P(unsafe) per time key): one series, or one per pair
    series = (
        [(pair, lambda r, pair=pair: r["pairs"][pair]["p_unsafe"]) for pair in result["pairs"]]
        if vehicle
        else [("", lambda r: r["p_unsafe"])]
    )
    grid = result["grid"]
    times = [f"{t:g}" for t in result["analysis_times_s"] or []]
    rows = result["points"]
    ix = max(range(len(grid)), key=lambda i: (len(grid[i]["values"]), -i))
    x_key = grid[ix]["key"]
    others = grid[:ix] + grid[ix + 1 :]
    combos = list(itertools.product(*(a["values"] for a in others))) or [()]
    fig, axes = plt.subplots(1, max(len(times), 1), figsize=(5.2 * max(len(times), 1), 4.0))
    axes = np.atleast_1d(axes)
    target = (result.get("target") or {}).get("p")
    for ax, t in zip(axes, times, strict=False):
        for (name, p_of), combo in itertools.product(series, combos):
            sel = [
                r
                for r in rows
                if all(r["values"][a["key"]] == v for a, v in zip(others, combo, strict=True))
            ]
            xs, ps, lo, hi = [], [], [], []
            for r in sel:
                p = p_of(r)[t] if r["ok"] else None
                xs.append(r["values"][x_key])
                ps.append(np.nan if p is None or p["p"] is None else p["p"])
                ci = (p or {}).get("ci95") or [np.nan, np.nan]
                lo.append(ci[0])
                hi.append(ci[1])
            xs, ps, lo, hi = map(np.asarray, (xs, ps, lo, hi))
            label = ", ".join(
                [name] * bool(name)
                + [f"{a['key']}={v:g}" for a, v in zip(others, combo, strict=True)]
            )
            line = ax.plot(xs, ps, "o-", label=label or None)[0]
            if np.isfinite(lo).any():
                err = np.vstack([np.maximum(ps - lo, 0.0), np.maximum(hi - ps, 0.0)])
                ax.errorbar(xs, ps, yerr=err, fmt="none", ecolor=line.get_color(), capsize=3)
        if target is not None:
            ax.axhline(target, color="r", ls="--", lw=1, label=f"target {target:g}")
        ax.set_xlabel(x_key)
        ax.set_ylabel("P(safe measure < safe distance)" if vehicle else "P(d_rel < safe distance)")
        ax.set_title(f"+{t} s {time_words(result)} ({result['method'].upper()})")
        ax.grid(alpha=0.3)
        if others or target is not None or vehicle:
            ax.legend(fontsize=7)
    return _save(fig, path)


def write_p_unsafe(path: Path, result: dict) -> Path:
    """`p_unsafe` written atomically: a stop mid-draw leaves no partial PNG."""
    import os

    tmp = path.with_name(f".{path.stem}.tmp.png")
    p_unsafe(tmp, result)
    os.replace(tmp, path)
    return path
