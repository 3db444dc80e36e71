"""The campaign recording's statistical series: the percentile envelope and the histograms.

Helpers of `sepmj.views.campaign_record` (see its docstring for the entities);
the statistics come from `sepmj.uq.envelope`, nothing is computed for drawing here
beyond binning.
"""

from __future__ import annotations

import numpy as np
import rerun as rr

from sepmj.uq.envelope import label, percentile_envelope
from sepmj.views.campaign_blueprint import CI_ROOT, HIGH_PATH, LOW_PATH, MEDIAN_PATH, histogram_path
from sepmj.views.record import TIMELINE, durations

# Colours that read on the viewer's dark theme.
MEAN_RGB = (90, 200, 235)
MEDIAN_RGB = (240, 240, 240)
PERCENTILE_RGB = (235, 140, 30)
CI_RGBA = (235, 140, 30, 150)
SAFE_RGB = (220, 50, 50)
HIST_RGB = (60, 110, 220)


def log_envelope(rec: rr.RecordingStream, t_grid: np.ndarray, curves: np.ndarray) -> None:
    """The empirical percentiles of curves (n, G) m on t_grid (G,) s, with their intervals."""
    env = percentile_envelope(curves)
    names = {LOW_PATH: 0, MEDIAN_PATH: 1, HIGH_PATH: 2}
    for entity, i in names.items():
        rgb, width = (MEDIAN_RGB, 2.0) if i == 1 else (PERCENTILE_RGB, 1.5)
        name = f"{label(env.probabilities[i])} [m]" + (" (median)" if i == 1 else "")
        rec.log(entity, rr.SeriesLines(names=name, colors=[rgb], widths=width), static=True)
        ok = np.isfinite(env.values[i])
        rec.send_columns(
            entity,
            indexes=[rr.TimeColumn(TIMELINE, duration=durations(t_grid[ok]))],
            columns=rr.Scalars.columns(scalars=env.values[i][ok]),
        )
        for side, bound in (("lower", env.lower[i]), ("upper", env.upper[i])):
            ok = np.isfinite(bound)
            if not ok.any():
                continue  # too few samples for this bound anywhere
            path = f"{CI_ROOT}/{label(env.probabilities[i]).lower()}/{side}"
            ci = f"{100 * env.confidence:g} % CI"
            rec.log(
                path,
                rr.SeriesLines(
                    names=f"{label(env.probabilities[i])} {ci} {side} [m]",
                    colors=[CI_RGBA],
                    widths=0.75,
                ),
                static=True,
            )
            rec.send_columns(
                path,
                indexes=[rr.TimeColumn(TIMELINE, duration=durations(t_grid[ok]))],
                columns=rr.Scalars.columns(scalars=bound[ok]),
            )


def log_histogram(
    rec: rr.RecordingStream, t_s: float, d_m: np.ndarray, safe_m: float, bins: int
) -> None:
    """The static histogram of d_m (n,) m at t_s s after release, and the safe-distance bar.

    NaN values are left out; nothing is logged if none is finite.
    """
    d = np.asarray(d_m, dtype=float)
    d = d[np.isfinite(d)]
    if not len(d):
        return
    counts, edges = np.histogram(d, bins=bins)
    rec.log(
        histogram_path(t_s),
        rr.BarChart(
            counts.astype(np.float64),
            color=HIST_RGB,
            abscissa=0.5 * (edges[:-1] + edges[1:]),
            widths=np.diff(edges),
        ),
        rr.AnyValues(bin_edges_m=edges, time_after_release_s=t_s),
        static=True,
    )
    rec.log(
        f"{histogram_path(t_s)}/safe_distance",
        rr.BarChart(
            [float(counts.max())],
            color=SAFE_RGB,
            abscissa=[safe_m],
            widths=[0.5 * float(np.diff(edges).mean())],
        ),
        static=True,
    )
