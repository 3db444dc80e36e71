"""The Rerun recording of a separation of any number of bodies.

`write_vehicle_recording` writes an `.rrd` file from the data contract of
`sepmj.views.vehicle` (an MjModel, body and pair names, the trace, the events).
Layout (timeline "sim_time", a duration: s from the run's start):

- `world`: static view coordinates (right-handed, z up) and `origin_m`, the
  first body's CG at the first sample: 3D positions are written relative to it,
  because Rerun stores them as float32 (see `sepmj.views.record`).
- `world/bodies/<body>`: a Transform3D per sample (the body's frame origin, its
  CG, and attitude); under it, static geometry from the MjModel:
  `geom/<name>` (visual and collision-only geoms) and `collision/<name>`
  (every collision geom, wireframe, hidden by the blueprint).
- `world/trajectory/<body>`: static, the body's CG path.
- `plots/d_rel/<pair>` and `plots/clearance/<pair>`: Scalars per sample (float64,
  the trace values exactly; infinite clearances are gaps), and
  `plots/d_rel/safe_distance`, the safe distance as a constant line;
  `plots/mach/<body>` when the trace has "mach".
- `events`: TextLog entries.

The blueprint (`vehicle_blueprint`) shows the bodies from the first pair's first
body (a chase camera, as `sepmj.views.record`'s stage views) and, in a tab, the
inertial trajectories; beside them the d_rel and clearance panels, a series per
pair, and the events.

Names are escaped as entity path parts, so a body may be called anything.
"""

from __future__ import annotations

import uuid
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from sepmj.views.record import RELATIVE_STRIDE, durations, to_body
from sepmj.views.record_blueprint import TIMELINE, eye_controls, eye_for
from sepmj.views.record_geometry import log_body_geometry, xyzw
from sepmj.views.vehicle import SAFE_RGB, Pair, body_ids, body_radius_m, check_trace, finite, rgb

if TYPE_CHECKING:
    import mujoco

__all__ = [
    "SAFE_PATH",
    "body_entity",
    "reference_body",
    "series_entity",
    "vehicle_blueprint",
    "view_eyes",
    "write_vehicle_recording",
]

SAFE_PATH = "plots/d_rel/safe_distance"
MIN_VIEW_M = 2.0  # the 3D views hold at least this much about the bodies


def _part(name: str) -> str:
    return rr.escape_entity_path_part(name)


def body_entity(body: str) -> str:
    """The entity path of a body's frame: `world/bodies/<body>`."""
    return f"world/bodies/{_part(body)}"


def series_entity(kind: str, name: str) -> str:
    """The entity path of a series: `plots/<kind>/<pair or body>`."""
    return f"plots/{kind}/{_part(name)}"


def _series_view(name: str, paths: list[str]) -> rrb.TimeSeriesView:
    return rrb.TimeSeriesView(
        name=name,
        origin="/",
        contents=paths,
        plot_legend=rrb.PlotLegend(rrb.Corner2D.LeftTop),
    )


def reference_body(bodies: Sequence[str], pairs: Sequence[Pair]) -> str:
    """The body whose frame the chase view uses: the first pair's first body."""
    return pairs[0][1] if pairs else bodies[0]


def view_eyes(bodies: Sequence[str], pairs: Sequence[Pair], pos_m, quat_wxyz, reach_m) -> dict:
    """The fixed eye of each 3D view: "chase" in the reference body's frame, holding
    every body's CG over the run; "inertial" in `world`, holding the paths.

    Args:
        pos_m: (T, B, 3) CGs relative to the recording's origin, m.
        quat_wxyz: (T, B, 4) attitudes.
        reach_m: the largest body's radius, m: the least extent held in view.
    """
    k = slice(None, None, RELATIVE_STRIDE)
    r = list(bodies).index(reference_body(bodies, pairs))
    q = np.asarray(quat_wxyz)[k, r]
    rel = [to_body(q, pos_m[k, i] - pos_m[k, r]) for i in range(len(bodies))]
    return {
        "chase": eye_for(np.vstack(rel), reach_m),
        "inertial": eye_for(np.reshape(pos_m[k], (-1, 3)), reach_m),
    }


def vehicle_blueprint(
    bodies: Sequence[str],
    pairs: Sequence[Pair],
    *,
    eyes: dict | None = None,
    mach: bool = False,
    video: bool = False,
) -> rrb.Blueprint:
    """The viewer layout: left, the 3D scene over the events; right, d_rel with the
    safe distance, clearance, and Mach if recorded.

    The 3D scene has two tabs: the bodies seen from the reference body's frame
    (`reference_body`: a chase camera that moves and turns with it, so that the
    separation stays in view however fast the vehicle flies), and the inertial
    trajectories. Collision geoms are hidden in both.

    Args:
        bodies, pairs: the names (see `sepmj.views.vehicle`).
        eyes: "chase", "inertial" -> a `record_blueprint.Eye` for that view (see
            `view_eyes`); None or a missing key: Rerun's default eye.
        mach: add the Mach panel.
        video: add a tab of the rendered key frames (`video/keyframe`).
    """
    eyes = eyes or {}
    ref = reference_body(bodies, pairs)
    hidden = [f"- {body_entity(b)}/collision/**" for b in bodies]
    chase = rrb.Spatial3DView(
        name=f"bodies ({ref} frame)",
        origin=body_entity(ref),
        contents=["world/**", "- world/trajectory/**", *hidden],
        eye_controls=eye_controls(eyes.get("chase")),
    )
    inertial = rrb.Spatial3DView(
        name="inertial trajectories",
        origin="world",
        contents=["world/**", *hidden],
        eye_controls=eye_controls(eyes.get("inertial")),
    )
    events = rrb.TextLogView(
        name="events",
        origin="events",
        columns=rrb.TextLogColumns(text_log_columns=["LogLevel", "Body"]),
    )
    plots = [
        _series_view("d_rel [m]", [*(series_entity("d_rel", p[0]) for p in pairs), SAFE_PATH]),
        _series_view("clearance [m]", [series_entity("clearance", p[0]) for p in pairs]),
    ]
    if mach:
        plots.append(_series_view("Mach", [series_entity("mach", b) for b in bodies]))
    stills = [rrb.Spatial2DView(name="rendered key frames", origin="video")] if video else []
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(rrb.Tabs(chase, inertial, *stills), events, row_shares=[3, 1]),
            rrb.Vertical(*plots),
            column_shares=[3, 2],
        ),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(timeline=TIMELINE, state="collapsed"),
    )


def write_vehicle_recording(
    path: str | Path,
    model: mujoco.MjModel,
    bodies: Sequence[str],
    pairs: Sequence[Pair],
    trace: dict,
    events: Sequence[tuple[float, str]],
    *,
    title: str,
    safe_distance_m: float,
    application_id: str = "sepmj",
    frames: Sequence[tuple[float, np.ndarray]] = (),
    sinks: Sequence[rr.GrpcSink] = (),
) -> Path:
    """Write a separation of any number of bodies to an .rrd file (see the module docstring).

    Args:
        path: the .rrd file (its folder is created; an existing file is replaced).
        model: the compiled model; each body's geometry is read from it.
        bodies: the body names, in the order of the trace's body axis.
        pairs: (pair name, body a, body b) each, in the order of the trace's pair axis.
        trace: the arrays of `sepmj.views.vehicle` ("t_s", "pos_m", "quat_wxyz",
            "d_rel_m", "clearance_m", optionally "mach").
        events: (time s from the run's start, text) each.
        title: the recording's name in the viewer.
        safe_distance_m: drawn as a constant line on the d_rel panel, m.
        application_id: the Rerun application id.
        frames: rendered key frames, (time after release s, (H, W, 3) uint8) each,
            logged as images under `video/keyframe` (`sepmj.views.vehicle_video`).
        sinks: live Rerun sinks (a viewer over gRPC, see `sepmj.views.live`) that
            get the same stream as the file.

    Returns:
        The path written, once the file is complete (flushed and closed).

    Raises:
        ValueError: the trace disagrees with the bodies and pairs, or a body is
            not a child of the world in the model.
    """
    tr = check_trace(bodies, pairs, trace)
    ids = body_ids(model, bodies)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    t = tr["t_s"]
    times = [rr.TimeColumn(TIMELINE, duration=durations(t))]
    pos = finite(tr["pos_m"])
    origin = pos[0, 0].copy()
    rel = pos - origin
    reach = max([body_radius_m(model, b) for b in ids] + [MIN_VIEW_M])
    eyes = view_eyes(bodies, pairs, rel, tr["quat_wxyz"], reach)
    blueprint = vehicle_blueprint(bodies, pairs, eyes=eyes, mach="mach" in tr, video=bool(frames))

    rec = rr.RecordingStream(application_id, recording_id=uuid.uuid4())
    if sinks:
        rec.set_sinks(rr.FileSink(path), *sinks, default_blueprint=blueprint)
    else:
        rec.save(path, default_blueprint=blueprint)
    try:
        rec.send_recording_name(title)
        for t_f, img in frames:
            rec.set_time(TIMELINE, duration=float(t_f))
            rec.log("video/keyframe", rr.Image(img).compress(jpeg_quality=90))
        # ---------------------------------------------------- static scene
        rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        rec.log("world", rr.AnyValues(origin_m=origin), static=True)
        for i, (body, b) in enumerate(zip(bodies, ids, strict=True)):
            log_body_geometry(rec, model, b, body_entity(body))
            rec.log(
                f"world/trajectory/{_part(body)}",
                rr.LineStrips3D(
                    [rel[:, i]], colors=[rgb(i)], radii=rr.components.Radius.ui_points(1.5)
                ),
                static=True,
            )
        # ---------------------------------------------------- per sample 3D
        quat = xyzw(tr["quat_wxyz"])
        for i, body in enumerate(bodies):
            rec.send_columns(
                body_entity(body),
                indexes=times,
                columns=rr.Transform3D.columns(translation=rel[:, i], quaternion=quat[:, i]),
            )
        # ---------------------------------------------------- time series
        series = [("d_rel", p[0], "d_rel_m", j, rgb(j), "m") for j, p in enumerate(pairs)]
        series += [("clearance", p[0], "clearance_m", j, rgb(j), "m") for j, p in enumerate(pairs)]
        if "mach" in tr:
            series += [("mach", b, "mach", i, rgb(i), "") for i, b in enumerate(bodies)]
        for kind, name, key, col, colour, unit in series:
            entity = series_entity(kind, name)
            label = f"{name} [{unit}]" if unit else name
            rec.log(entity, rr.SeriesLines(names=label, colors=[colour], widths=1.5), static=True)
            rec.send_columns(
                entity, indexes=times, columns=rr.Scalars.columns(scalars=finite(tr[key][:, col]))
            )
        safe = float(safe_distance_m)
        rec.log(
            SAFE_PATH,
            rr.SeriesLines(names="safe distance [m]", colors=[SAFE_RGB], widths=1.0),
            static=True,
        )
        rec.send_columns(
            SAFE_PATH,
            indexes=[rr.TimeColumn(TIMELINE, duration=durations(t[[0, -1]]))],
            columns=rr.Scalars.columns(scalars=[safe, safe]),
        )
        # ---------------------------------------------------- events
        ev = sorted(((float(e[0]), str(e[1])) for e in events), key=lambda e: e[0])
        if ev:
            rec.send_columns(
                "events",
                indexes=[rr.TimeColumn(TIMELINE, duration=durations(np.array([e[0] for e in ev])))],
                columns=rr.TextLog.columns(
                    text=[e[1] for e in ev], level=[str(rr.TextLogLevel.INFO)] * len(ev)
                ),
            )
    finally:
        rec.flush()
        rec.disconnect()
    return path
