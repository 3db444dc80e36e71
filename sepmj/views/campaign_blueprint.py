"""The viewer layout of a campaign recording (`sepmj.views.campaign_record`), apart from logging.

Left: d_rel against time (the empirical percentile envelope with its intervals,
the mean, the safe distance and the sampled curves; colours named in the title,
a legend of 200 curves would bury the plot), the min-clearance sample's
clearance with its minimum marked, and one histogram per analysis time with the
safe distance as a red bar. Right: the min-clearance sample in the two stage
views of a single-run recording (each in the stage's body frame), above the
summary and that sample's events. Side panels collapsed, the time panel to its
one-row bar.
"""

from __future__ import annotations

from collections.abc import Sequence

import rerun.blueprint as rrb

from sepmj.views.record_blueprint import TIMELINE, Eye, stage_view, time_window

ENVELOPE = "plots/envelope"
MEAN_PATH = f"{ENVELOPE}/mean"
MEDIAN_PATH = f"{ENVELOPE}/median"
LOW_PATH = f"{ENVELOPE}/p0.135"
HIGH_PATH = f"{ENVELOPE}/p99.865"
CI_ROOT = f"{ENVELOPE}/ci"  # ci/<percentile>/lower, ci/<percentile>/upper
SAFE_PATH = f"{ENVELOPE}/safe_distance"
TRAJECTORIES_PATH = "plots/trajectories"
WORST_ROOT = "worst"
WORST_MIN_PATH = "plots/worst_clearance/minimum"
HISTOGRAM_ROOT = "histograms"
SUMMARY_PATH = "summary"


def histogram_path(t_s: float) -> str:
    """Entity path of the d_rel histogram at t_s s after release."""
    return f"{HISTOGRAM_ROOT}/d_rel_at_{t_s:g}s"


def campaign_blueprint(
    analysis_times_s: Sequence[float] = (),
    *,
    worst_index: int | None = None,
    eyes: dict[str, Eye] | None = None,
    clearance_window_s: tuple[float, float] | None = None,
) -> rrb.Blueprint:
    """The viewer layout of a campaign recording (see the module docstring).

    Args:
        analysis_times_s: the campaign's analysis times (one histogram view each).
        worst_index: the min-clearance sample's index, for the view names.
        eyes: "payload", "booster" -> the fixed eye of that stage view (m, in its
            frame), as `sepmj.views.record.view_eyes` gives them; None: Rerun's own.
        clearance_window_s: (start, end) s after release, the clearance panel's time
            axis, so that its smallest value after the stroke reads; None: the whole run.
    """
    eyes = eyes or {}
    who = f"sample {worst_index}" if worst_index is not None else "min-clearance sample"
    envelope = rrb.TimeSeriesView(
        name="d_rel [m]: median (white), mean (cyan), P0.135–P99.865 (orange; thin: 95 % CI), "
        "safe (red), samples (grey)",
        origin="/",
        contents=[
            TRAJECTORIES_PATH,
            f"{CI_ROOT}/**",
            LOW_PATH,
            HIGH_PATH,
            MEDIAN_PATH,
            MEAN_PATH,
            SAFE_PATH,
        ],
        plot_legend=rrb.PlotLegend(visible=False),
    )
    clearance = rrb.TimeSeriesView(
        name=f"{who}, the smallest clearance after the spring stroke: clearance [m]",
        origin="/",
        contents=[f"{WORST_ROOT}/plots/clearance", WORST_MIN_PATH],
        plot_legend=rrb.PlotLegend(rrb.Corner2D.RightBottom),
        axis_x=time_window(clearance_window_s),
    )
    hist_views = [
        rrb.BarChartView(
            name=f"d_rel at +{t:g} s [m]: count (blue), safe distance (red)",
            origin=histogram_path(t),
            contents="$origin/**",
            plot_legend=rrb.PlotLegend(visible=False),
        )
        for t in analysis_times_s
    ]
    left = rrb.Vertical(
        envelope,
        clearance,
        *([rrb.Horizontal(*hist_views)] if hist_views else []),
        row_shares=[4, 2, 3] if hist_views else [2, 1],
    )
    stages = rrb.Horizontal(
        stage_view(
            f"{who}: payload, riser, chute", f"{WORST_ROOT}/world", "payload", eyes.get("payload")
        ),
        stage_view(f"{who}: booster", f"{WORST_ROOT}/world", "booster", eyes.get("booster")),
        column_shares=[3, 2],
    )
    texts = rrb.Tabs(
        rrb.TextDocumentView(name="summary", origin=SUMMARY_PATH, contents="$origin"),
        rrb.TextLogView(name=f"{who}: events", origin=f"{WORST_ROOT}/events"),
    )
    return rrb.Blueprint(
        rrb.Horizontal(
            left,
            rrb.Vertical(stages, texts, row_shares=[1, 1]),
            column_shares=[1, 1],
        ),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(timeline=TIMELINE, state="collapsed"),
    )
