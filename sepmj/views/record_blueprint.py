"""The viewer layout of a single-run recording (`sepmj.views.record`), apart from its logging.

What a user sees on `rerun separation.rrd`, at the viewer's default window size
and with no clicks:

- left, top: two 3D views in a stage's body frame (origin `world/payload`,
  `world/booster`: a chase camera that moves and turns with the stage), each
  with its eye placed from the run's extents (`eye_for`), so the stage is in
  view at a legible size at every time: "payload, riser, chute" and "booster".
  The other stage's path relative to this one is drawn in each. (A frame
  following the CG without turning would need a transform per sample more,
  about 10 % of the file.)
- left, bottom: the inertial trajectories (`world/trajectory/**`) beside the
  events log, sized for every event.
- right: a 3 x 3 grid of plots, one quantity each, the series named in the
  title with their colour (legends would cover the curves at this size), the
  spring force alone on a window of its stroke.

The side panels start collapsed, the time panel collapsed to its one-row bar.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import rerun.blueprint as rrb

from sepmj.views.record_geometry import STAGES

TIMELINE = "sim_time"
SAFE_PATH = "plots/d_rel/safe_distance"
# The eye looks from the side (body -y), a little from above and behind.
EYE_DIRECTION = np.array([-0.15, -1.0, 0.3]) / np.linalg.norm([-0.15, -1.0, 0.3])
EYE_MARGIN = 1.3  # distance / extent: the perspective eye then holds the extent in view
LEFT_TOP, RIGHT_TOP = rrb.Corner2D.LeftTop, rrb.Corner2D.RightTop


@dataclass(frozen=True)
class Eye:
    """A fixed 3D eye in a view's frame.

    Attributes:
        look_target: (3,) m, the point looked at.
        position: (3,) m, the eye.
    """

    look_target: tuple[float, float, float]
    position: tuple[float, float, float]


def eye_for(points_m: np.ndarray, min_extent_m: float) -> Eye:
    """An eye that holds points_m (K, 3) in m (NaN rows ignored) in view.

    Looks at the centre of their bounding box from EYE_DIRECTION, at EYE_MARGIN
    times the larger of their half-diagonal and min_extent_m.
    """
    p = np.asarray(points_m, dtype=float).reshape(-1, 3)
    p = p[np.all(np.isfinite(p), axis=1)]
    if not len(p):
        p = np.zeros((1, 3))
    lo, hi = p.min(axis=0), p.max(axis=0)
    centre = 0.5 * (lo + hi)
    extent = max(0.5 * float(np.linalg.norm(hi - lo)), min_extent_m)
    pos = centre + EYE_MARGIN * 2.0 * extent * EYE_DIRECTION
    return Eye(tuple(map(float, centre)), tuple(map(float, pos)))


def eye_controls(eye: Eye | None) -> rrb.EyeControls3D | None:
    if eye is None:
        return None
    return rrb.EyeControls3D(
        kind=rrb.Eye3DKind.Orbital,
        look_target=eye.look_target,
        position=eye.position,
        eye_up=(0.0, 0.0, 1.0),
    )


def _stage_view(name: str, stage: str, eye: Eye | None) -> rrb.Spatial3DView:
    """A 3D view in the body frame of `stage`: the vehicle, not the inertial paths."""
    return stage_view(name, "world", stage, eye)


def stage_view(name: str, root: str, stage: str, eye: Eye | None) -> rrb.Spatial3DView:
    """A 3D view of the scene under `root` (e.g. "world") in the body frame of `stage`.

    Shows everything but the inertial trajectories, the collision geoms and the
    other stage's relative path (drawn in its own frame, it would mislead here).
    """
    other = "payload" if stage == "booster" else "booster"
    return rrb.Spatial3DView(
        name=name,
        origin=f"{root}/{stage}",
        contents=[
            f"{root}/**",
            f"- {root}/trajectory/**",
            f"- {root}/{other}/relative/**",
            *(f"- {root}/{s}/collision/**" for s in STAGES),
        ],
        eye_controls=eye_controls(eye),
    )


def time_window(window_s: tuple[float, float] | None) -> rrb.TimeAxis | None:
    """A time axis showing (start, end) s after release, or None (the whole run)."""
    if window_s is None:
        return None
    return rrb.TimeAxis(
        view_range=rrb.TimeRange(
            start=rrb.TimeRangeBoundary.absolute(seconds=window_s[0]),
            end=rrb.TimeRangeBoundary.absolute(seconds=window_s[1]),
        )
    )


def _plot(
    name: str,
    *paths: str,
    legend: rrb.Corner2D | None = None,
    window_s: tuple[float, float] | None = None,
) -> rrb.TimeSeriesView:
    """A time-series panel; a legend only where it holds several series, in the
    corner that their curves leave free (legend None: no legend)."""
    axis_x = time_window(window_s)
    return rrb.TimeSeriesView(
        name=name,
        origin="/",
        contents=list(paths),
        plot_legend=rrb.PlotLegend(legend) if legend else rrb.PlotLegend(visible=False),
        axis_x=axis_x,
    )


def plot_grid(spring_window_s: tuple[float, float] = (-0.01, 0.1)) -> rrb.Grid:
    """The 3 x 3 plots: every SERIES entity of `sepmj.views.record` in one panel."""
    return rrb.Grid(
        _plot("d_rel [m]", "plots/d_rel/d_rel", SAFE_PATH, legend=LEFT_TOP),
        _plot("clearance [m]", "plots/clearance"),
        _plot("spring force [N]", "plots/spring_force", window_s=spring_window_s),
        _plot("riser, chute [N]", "plots/riser_tension", "plots/drag/chute", legend=RIGHT_TOP),
        _plot("Mach", "plots/mach/booster", "plots/mach/payload", legend=RIGHT_TOP),
        _plot("q [Pa]", "plots/q/booster", "plots/q/payload", legend=RIGHT_TOP),
        _plot("incidence [deg]", "plots/alpha/booster", "plots/alpha/payload", legend=RIGHT_TOP),
        _plot(
            "drag, thrust [N]",
            "plots/drag/booster",
            "plots/drag/payload",
            "plots/thrust",
            legend=RIGHT_TOP,
        ),
        _plot("chute S·C_D [m²]", "plots/chute_cd_s"),
        grid_columns=3,
    )


def default_blueprint(
    *,
    eyes: dict[str, Eye] | None = None,
    spring_window_s: tuple[float, float] = (-0.01, 0.1),
    video: bool = False,
) -> rrb.Blueprint:
    """The viewer layout of a single-run recording (see the module docstring).

    Args:
        eyes: "payload", "booster" -> the fixed eye of that stage's view, in its
            frame (m); "inertial" -> that of the trajectories, in `world` (m). None
            or a missing key: Rerun's default eye.
        spring_window_s: (start, end) s after release, the spring panel's time axis.
        video: add a tab of the rendered key frames (`video/keyframe`).
    """
    eyes = eyes or {}
    stages = rrb.Horizontal(
        _stage_view("payload, riser, chute (payload frame)", "payload", eyes.get("payload")),
        _stage_view("booster (booster frame)", "booster", eyes.get("booster")),
        column_shares=[3, 2],
    )
    inertial = rrb.Spatial3DView(
        name="inertial trajectories",
        origin="world",
        contents=["world/trajectory/**"],
        eye_controls=eye_controls(eyes.get("inertial")),
    )
    lower = [inertial]
    if video:
        lower = [rrb.Tabs(inertial, rrb.Spatial2DView(name="rendered key frames", origin="video"))]
    bottom = rrb.Horizontal(
        *lower,
        rrb.TextLogView(
            name="events",
            origin="events",
            columns=rrb.TextLogColumns(text_log_columns=["LogLevel", "Body"]),
        ),
        column_shares=[1, 1],
    )
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(stages, bottom, row_shares=[3, 2]),
            plot_grid(spring_window_s),
            column_shares=[1, 1],
        ),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(timeline=TIMELINE, state="collapsed"),
    )
