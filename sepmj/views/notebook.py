"""Figures of the Python API's results (`sepmj.api`), for notebooks.

Unlike the command line's figures (`sepmj.views.plots`, written to files with
the Agg backend) these leave matplotlib's backend alone, so that a notebook
shows them inline; each returns its Figure and saves it only when given a path.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from matplotlib.figure import Figure


def _finish(fig: Figure, path: str | Path | None) -> Figure:
    fig.tight_layout()
    if path is not None:
        fig.savefig(path)
    return fig


def simulation_figure(
    t_s: np.ndarray,
    pairs: dict[str, dict[str, np.ndarray]],
    positions_m: dict[str, np.ndarray],
    *,
    safe_distance_m: float,
    title: str,
    time_label: str,
    path: str | Path | None = None,
) -> Figure:
    """Left: each pair's d_rel (solid) and clearance (dashed) against time, m,
    with the safe distance; right: each body's (T, 3) path relative to the first
    body's, x against z, m."""
    import matplotlib.pyplot as plt

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.2), dpi=100)
    for name, p in pairs.items():
        (line,) = ax.plot(t_s, p["d_rel_m"], lw=2, label=f"{name} d_rel")
        ax.plot(t_s, p["clearance_m"], lw=1, ls="--", color=line.get_color(), label="clearance")
    ax.axhline(safe_distance_m, color="r", lw=1, label=f"safe distance {safe_distance_m:g} m")
    ax.set_xlabel(time_label)
    ax.set_ylabel("distance [m]")
    ax.set_title(f"{title}: distances")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    ref_name, ref = next(iter(positions_m.items()))
    for name, pos in positions_m.items():
        rel = pos - ref
        bx.plot(rel[:, 0], rel[:, 2], lw=1.5, label=name)
        bx.plot(rel[-1:, 0], rel[-1:, 2], "o", ms=4, color=bx.lines[-1].get_color())
    bx.set_xlabel(f"x - x({ref_name}) [m]")
    bx.set_ylabel(f"z - z({ref_name}) [m]")
    bx.set_title(f"paths relative to the {ref_name} (dot: the end)")
    bx.grid(alpha=0.3)
    bx.legend(fontsize=7)
    return _finish(fig, path)


def stats_figure(
    table: dict[str, np.ndarray], *, title: str, path: str | Path | None = None
) -> Figure:
    """E and E +- 3 sigma of each output against its analysis time, one panel
    per output (a `table` of `sepmj.api` FOSM and Monte Carlo results)."""
    import matplotlib.pyplot as plt

    names = list(dict.fromkeys(table["output"].tolist()))
    fig, axes = plt.subplots(1, len(names), figsize=(3.6 * len(names), 3.6), dpi=100)
    for ax, name in zip(np.atleast_1d(axes), names, strict=True):
        k = table["output"] == name
        t, m = table["t_s"][k], table["mean"][k]
        lo, hi = table["minus3sigma"][k], table["plus3sigma"][k]
        ax.errorbar(t, m, yerr=[m - lo, hi - m], fmt="o-", capsize=4, label="E, E +- 3 sigma")
        ax.set_xlabel("time [s]")
        ax.set_title(name, fontsize=9)
        ax.grid(alpha=0.3)
    np.atleast_1d(axes)[0].legend(fontsize=7)
    fig.suptitle(title)
    return _finish(fig, path)


def sobol_bars(
    parameters: list[str],
    first_order: dict[str, dict[str, float]],
    total_order: dict[str, dict[str, float]],
    *,
    title: str,
    path: str | Path | None = None,
) -> Figure:
    """First-order and total Sobol' indices of each parameter, one panel per output."""
    import matplotlib.pyplot as plt

    outs = list(first_order)
    fig, axes = plt.subplots(
        1, len(outs), figsize=(3.6 * len(outs), 3.2 + 0.15 * len(parameters)), dpi=100
    )
    y = np.arange(len(parameters))
    for ax, o in zip(np.atleast_1d(axes), outs, strict=True):
        ax.barh(y - 0.2, [first_order[o][p] for p in parameters], 0.4, label="S1")
        ax.barh(y + 0.2, [total_order[o][p] for p in parameters], 0.4, label="ST")
        ax.set_yticks(y, parameters if ax is np.atleast_1d(axes)[0] else [""] * len(y), fontsize=7)
        ax.set_title(o, fontsize=9)
        ax.grid(alpha=0.3, axis="x")
    np.atleast_1d(axes)[0].legend(fontsize=7)
    fig.suptitle(title)
    return _finish(fig, path)
