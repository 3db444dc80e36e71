"""Figures of FOSM and Monte Carlo campaigns (consumers of results only).

Analogues of the paper's figures: Fig. 2b (the envelope of d_rel against time:
FOSM's normal E +- 3 sigma; for Monte Carlo the empirical 0.135-99.865 %
percentile band with its 95 % confidence intervals, `sepmj.uq.envelope`),
Fig. 3 (running mean), Fig. 4 (distributions of d_rel), Fig. 5 (payload drag
distribution). A title names the paper's figure only for a scenario whose
`[reference.figures]` declares it (`caption`); any other figure is titled with
its scenario's name.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from scipy import stats as st  # noqa: E402

from sepmj.uq import stats  # noqa: E402
from sepmj.uq.envelope import Envelope, percentile_envelope  # noqa: E402
from sepmj.views.vehicle import time_words  # noqa: E402


def _save(fig, path: Path) -> Path:
    """Lay out, write and close a figure."""
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def _finish_envelope(fig, ax, path: Path, safe_m: float, title: str) -> Path:
    """The safe line, labels, grid and legend of a d_rel envelope figure; saved."""
    ax.axhline(safe_m, color="r", lw=1, label=f"safe distance {safe_m:g} m")
    ax.set_xlabel("time after separation [s]")
    ax.set_ylabel("d_rel [m]")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    return _save(fig, path)


def _hist_with_normal(ax, x: np.ndarray, label=None, fit_label=None) -> None:
    """A density histogram of x (n,) with the normal law of its mean and std."""
    ax.hist(x, bins=60, density=True, alpha=0.6, label=label)
    if len(x) > 1:
        g = np.linspace(x.min(), x.max(), 200)
        ax.plot(g, st.norm.pdf(g, x.mean(), x.std(ddof=1)), lw=1.5, label=fit_label)


def envelope(
    path: Path,
    grid: dict,
    safe_m: float,
    title: str,
    other: dict | None = None,
    other_label: str = "",
    band_label: str = "E ± 3σ",
) -> Path:
    """E and E +- 3 sigma (a normal law's band, as FOSM gives it) of d_rel against time.

    Args:
        grid: {"t_s", "mean", "std"} lists on the grid, s and m.
        band_label: the band's legend, naming the method it comes from.
    """
    t = np.asarray(grid["t_s"])
    m, s = np.asarray(grid["mean"]), np.asarray(grid["std"])
    fig, ax = plt.subplots(figsize=(7, 4.2), dpi=120)
    ax.fill_between(t, m - 3 * s, m + 3 * s, alpha=0.25, label=band_label)
    ax.plot(t, m, lw=2, label="E(d_rel)")
    ax.plot(t, m - 3 * s, lw=1, color="C0")
    if other is not None:
        to, mo, so = (np.asarray(other[k]) for k in ("t_s", "mean", "std"))
        ax.plot(to, mo, lw=1.5, ls="--", color="C3", label=f"E(d_rel) {other_label}")
        ax.plot(to, mo - 3 * so, lw=1, ls=":", color="C3", label=f"E − 3σ {other_label}")
        ax.plot(to, mo + 3 * so, lw=1, ls=":", color="C3")
    return _finish_envelope(fig, ax, path, safe_m, title)


def pair_envelopes(path: Path, c: dict) -> Path:
    """A vehicle's envelope comparison: one panel per pair, E and E +- 3 sigma of
    the measure its safe distance applies to (d_rel or clearance) at the
    analysis times, Monte Carlo as the band and FOSM dashed, the pair's safe
    distance as the red line.

    Args:
        path: the PNG to write.
        c: a vehicle's comparison (`sepmj.views.vreport.compare`), m and s.
    """
    pairs = c["pairs"]
    times = [f"{t:g}" for t in c["analysis_times_s"]]
    t_s = np.asarray(c["analysis_times_s"], dtype=float)
    n = max(len(pairs), 1)
    ncol = min(n, 2)
    nrow = -(-n // ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(5.6 * ncol, 3.8 * nrow), dpi=110, squeeze=False)
    for ax in axes.flat[len(pairs) :]:
        ax.set_visible(False)
    for ax, (name, e) in zip(axes.flat, pairs.items(), strict=False):
        key = "d_rel_m" if e["safe_measure"] == "d_rel" else "clearance_m"
        rows = [e["outputs"].get(f"{key}@{t}") for t in times]

        def col(method: str, i: int, rows=rows) -> np.ndarray:
            return np.array([np.nan if r is None or r[method][i] is None else r[method][i]
                             for r in rows], dtype=float)  # fmt: skip

        ax.fill_between(t_s, col("mc", 0), col("mc", 2), alpha=0.25, label="MC E ± 3σ")
        ax.plot(t_s, col("mc", 1), "o-", lw=2, label="MC E")
        ax.plot(t_s, col("fosm", 1), "s--", lw=1.5, color="C3", label="FOSM E")
        ax.plot(t_s, col("fosm", 0), ":", lw=1, color="C3", label="FOSM E ± 3σ")
        ax.plot(t_s, col("fosm", 2), ":", lw=1, color="C3")
        safe = e["safe_distance_m"]
        ax.axhline(safe, color="r", lw=1, label=f"safe distance {safe:g} m")
        ax.set_xlabel(f"time {time_words(c)} [s]")
        ax.set_ylabel(f"{e['safe_measure']} [m]")
        ax.set_title(name)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper left")
    fig.suptitle(f"E and E ± 3σ per pair, Monte Carlo (band) and FOSM: {c['scenario']}")
    return _save(fig, path)


def caption(title: str, sc, figure: str) -> str:
    """title, with "(<label> <figure>)" where sc's reference declares the figure
    (field `figure` of `[reference.figures]`), else with the scenario's name."""
    ref = sc.reference
    fig = getattr(ref.figures, figure) if ref is not None else ""
    return f"{title} ({ref.label} {fig})" if fig else f"{title}: {sc.name}"


def percentile_band(path: Path, t_s: np.ndarray, env: Envelope, safe_m: float, title: str) -> Path:
    """The empirical percentile envelope of d_rel against time, with its intervals.

    Args:
        t_s: (G,) s after separation.
        env: the envelope of d_rel on that grid, probabilities (low, median, high)
            as `sepmj.uq.envelope.PROBABILITIES`, m.
    """
    t = np.asarray(t_s, dtype=float)
    lo, med, hi = env.values
    pct = [f"{100 * p:.6g} %" for p in env.probabilities]
    ci = f"{100 * env.confidence:g} % CI"
    fig, ax = plt.subplots(figsize=(7, 4.2), dpi=120)
    ax.fill_between(t, lo, hi, alpha=0.25, color="C0", label=f"{pct[0]} – {pct[2]} (empirical)")
    for i, c in enumerate(("C0", "C1", "C0")):
        label = f"{ci} of each percentile, where n allows" if i == 0 else None
        ax.fill_between(t, env.lower[i], env.upper[i], color=c, alpha=0.35, lw=0, label=label)
    ax.plot(t, med, lw=2, color="C1", label=f"median ({pct[1]})")
    ax.plot(t, lo, lw=1, color="C0")
    ax.plot(t, hi, lw=1, color="C0")
    return _finish_envelope(fig, ax, path, safe_m, title)


def mc_figures(out: Path, table: dict, params, sc, st_json: dict) -> list[Path]:
    """convergence.png, histograms.png, payload_drag_pdf.png and envelope.png."""
    ok = ~table["failed"].astype(bool)
    times = sc.analysis.times_after_release_s
    paths = []
    fig, axes = plt.subplots(1, len(times), figsize=(5 * len(times), 3.8), dpi=110, squeeze=False)
    for j, t in enumerate(times):
        x = table["d_rel_m"][ok, j]
        m, h = stats.running_mean(x)
        k = np.arange(1, len(m) + 1)
        ax = axes[0, j]
        ax.fill_between(k, m - h, m + h, alpha=0.3, label="95% band")
        ax.plot(k, m, lw=1.2, label="running mean")
        ax.set_xscale("log")
        ax.set_xlabel("samples")
        ax.set_ylabel(f"E(d_rel) at +{t:g} s [m]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(caption("Monte Carlo convergence", sc, "convergence"))
    paths.append(_save(fig, out / "convergence.png"))

    fig, axes = plt.subplots(1, len(times), figsize=(5 * len(times), 3.8), dpi=110, squeeze=False)
    for j, t in enumerate(times):
        x = table["d_rel_m"][ok, j]
        ax = axes[0, j]
        _hist_with_normal(ax, x, "Monte Carlo", "normal fit")
        ax.axvline(sc.analysis.safe_distance_m, color="r", lw=1, label="safe distance")
        ax.set_xlabel(f"d_rel at +{t:g} s [m]")
        ax.set_ylabel("PDF")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(caption("Distribution of the relative distance", sc, "histograms"))
    paths.append(_save(fig, out / "histograms.png"))

    fig, ax = plt.subplots(figsize=(6, 3.8), dpi=110)
    x = table["payload_axial_n_at_sep"][ok]
    _hist_with_normal(ax, x)
    ax.set_xlabel("payload axial force at separation [N]")
    ax.set_ylabel("PDF")
    ax.set_title(caption("Payload drag distribution", sc, "payload_drag"))
    ax.grid(alpha=0.3)
    paths.append(_save(fig, out / "payload_drag_pdf.png"))

    t_grid = np.asarray(st_json["grid"]["t_s"], dtype=float)
    paths.append(
        percentile_band(
            out / "envelope.png",
            t_grid,
            percentile_envelope(table["d_rel_grid_m"][ok]),
            sc.analysis.safe_distance_m,
            f"{sc.name}: Monte Carlo, {int(ok.sum())} samples, empirical percentiles",
        )
    )
    return paths


def fosm_figures(out: Path, st_json: dict, safe_m: float) -> list[Path]:
    """envelope.png (paper Fig. 2b) and importance.png."""
    paths = [
        envelope(
            out / "envelope.png",
            st_json["grid"],
            safe_m,
            "FOSM (Eq. 7.1)",
            band_label="FOSM E ± 3σ (normal law)",
        )
    ]
    times = [f"{t:g}" for t in st_json["analysis_times_s"]]
    labels = [q["label"] for q in st_json["parameters"]]
    fig, ax = plt.subplots(figsize=(7, 3.8), dpi=110)
    w = 0.8 / len(times)
    for j, t in enumerate(times):
        imp = st_json["outputs"]["d_rel_m"][t]["importance"]
        vals = [imp[q["path"]] for q in st_json["parameters"]]
        ax.bar(np.arange(len(labels)) + j * w, vals, w, label=f"+{t} s")
    ax.set_xticks(np.arange(len(labels)) + w * (len(times) - 1) / 2, labels, rotation=20)
    ax.set_ylabel("importance factor of d_rel")
    ax.legend()
    ax.grid(alpha=0.3, axis="y")
    paths.append(_save(fig, out / "importance.png"))
    return paths
