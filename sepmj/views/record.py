"""Rerun recordings of a run: 3D scene, time-series plots, events and a blueprint.

`write_recording` turns one world of a traced `RunResult` into an `.rrd` file
that the Rerun Viewer (`rerun file.rrd`) opens with `default_blueprint()`'s
layout. Everything goes through an explicit `rr.RecordingStream`; the global
recording is never touched.

Layout of the recording (timeline "sim_time", a duration: s after clamp release):

- `world`: static view coordinates (right-handed, z up: x downrange, y crossrange).
- `world/booster`, `world/payload`: a Transform3D per sample (body frame origin,
  the stage CG, and orientation); under each, static geometry from the MjModel:
  `geom/<name>` (visual geoms, plus collision-only ones such as fins) and
  `collision/<name>` (every collision geom, hidden by the default blueprint).
- `world/chute`: the parachute as a point, radius growing with S*C_D;
  `world/riser`: a line strip from the payload's riser attachment to the chute.
- `world/trajectory/booster`, `world/trajectory/payload`: static CG paths.
- `world/<stage>/relative/<other stage>`: static, the other stage's CG path in
  this stage's body frame (every `RELATIVE_STRIDE`-th sample and the last): the
  relative motion, drawn in the stage views of `default_blueprint`
  (`sepmj.views.record_blueprint`), whose origin is the stage's body frame.
- `plots/...`: Scalars with SeriesLines styling (see `SERIES`), plus
  `plots/d_rel/safe_distance`, the analysis safe distance as a constant line.
- `events`: TextLog entries at clamp release, bag ejection, line stretch, disreef,
  spring stroke end and, for a failed world, the failure.

The recording is named "separation: <scenario name>" (Rerun's recording name
property), so the viewer lists it by more than its id.

3D positions are written relative to `origin_m`, the booster CG at the first
sample (logged as static AnyValues on `world`), because Rerun stores positions
and translations as float32: at tens of km from the launch site that would
round to millimetres, the scale of the first instants of separation. Scalars are
float64 and carry the trace values exactly.
"""

from __future__ import annotations

import uuid
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import rerun as rr

from sepmj.core.schema import Scenario
from sepmj.physics import parachute
from sepmj.sim.engine import RunResult
from sepmj.sim.model import Vehicle
from sepmj.views.record_blueprint import (
    SAFE_PATH,
    TIMELINE,
    Eye,
    default_blueprint,
    eye_for,
)
from sepmj.views.record_geometry import STAGES, log_geometry, xyzw

__all__ = ["SERIES", "TIMELINE", "default_blueprint", "durations", "write_recording"]

# Scalar series: entity path -> (trace key, legend name, RGB colour, scale to plot units).
SERIES: dict[str, tuple[str, str, tuple[int, int, int], float]] = {
    "plots/d_rel/d_rel": ("d_rel", "d_rel [m]", (30, 120, 220), 1.0),
    "plots/clearance": ("clearance", "clearance [m]", (40, 160, 80), 1.0),
    "plots/mach/booster": ("mach_booster", "booster Mach", (220, 110, 40), 1.0),
    "plots/mach/payload": ("mach_payload", "payload Mach", (60, 110, 220), 1.0),
    "plots/q/booster": ("q_booster", "booster q [Pa]", (220, 110, 40), 1.0),
    "plots/q/payload": ("q_payload", "payload q [Pa]", (60, 110, 220), 1.0),
    "plots/alpha/booster": ("alpha_booster", "booster alpha_t [deg]", (220, 110, 40), 180 / np.pi),
    "plots/alpha/payload": ("alpha_payload", "payload alpha_t [deg]", (60, 110, 220), 180 / np.pi),
    "plots/spring_force": ("spring_force", "spring force [N]", (40, 170, 60), 1.0),
    "plots/riser_tension": ("riser_tension", "riser tension [N]", (190, 90, 230), 1.0),
    "plots/drag/booster": ("drag_booster", "booster axial drag [N]", (220, 110, 40), 1.0),
    "plots/drag/payload": ("drag_payload", "payload axial drag [N]", (60, 110, 220), 1.0),
    "plots/drag/chute": ("chute_drag", "chute drag [N]", (230, 190, 20), 1.0),
    "plots/thrust": ("thrust", "residual thrust [N]", (200, 40, 40), 1.0),
    "plots/chute_cd_s": ("chute_cd_s", "chute S*C_D [m^2]", (230, 190, 20), 1.0),
}
STAGE_RGB = {"booster": (220, 110, 40), "payload": (60, 110, 220)}
CHUTE_RGB = (240, 200, 30)
CHUTE_MIN_RADIUS_M = 0.12  # the stowed bag's drawn radius
# The stage views hold at least this much around the stage CG in view (m): the
# payload with its nose, the booster with the payload's aft end at release.
PAYLOAD_VIEW_MIN_M = 3.0
BOOSTER_VIEW_MIN_M = 2.5
SPRING_WINDOW_S = 0.1  # the spring panel shows at least the first 0.1 s
RELATIVE_STRIDE = 4  # the relative paths keep every 4th sample: smooth, and a quarter the bytes


def stage_box(vehicle: Vehicle, stage: str) -> np.ndarray:
    """The stage's ends (2, 3) m on its body x axis, from its geoms' bounding spheres.

    A stage is slender along body x: the spheres give its length closely (the
    radius, in y and z, they would overstate ten times, so y = z = 0).
    """
    m = vehicle.model
    g = np.flatnonzero(np.asarray(m.geom_bodyid) == vehicle.body[stage])
    out = np.zeros((2, 3))
    if len(g):
        x, r = np.asarray(m.geom_pos)[g, 0], np.asarray(m.geom_rbound)[g]
        out[:, 0] = (x - r).min(), (x + r).max()
    return out


def to_body(quat_wxyz: np.ndarray, v_world: np.ndarray) -> np.ndarray:
    """World vectors (T, 3) in the body frames of the w-first unit quaternions (T, 4)."""
    q = np.asarray(quat_wxyz, dtype=float)
    v = np.asarray(v_world, dtype=float)
    w, u = q[:, :1], -q[:, 1:]  # the inverse rotation: conjugate
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def durations(t_s: np.ndarray) -> np.ndarray:
    """Times in s as timedelta64[ns], rounded (not truncated) to the nanosecond."""
    return np.rint(np.asarray(t_s, dtype=float) * 1e9).astype(np.int64).astype("timedelta64[ns]")


def view_eyes(tr: dict[str, np.ndarray], world: int, vehicle: Vehicle) -> dict[str, Eye]:
    """The fixed eye of each 3D view (see `default_blueprint`), m.

    The payload view holds the payload and the parachute over the whole run; the
    booster view the booster (both in the stage's body frame); the inertial
    view both trajectories (in `world`).

    Args:
        tr: the trace arrays, (T, N, 3) m positions.
        world: which world.
        vehicle: the compiled vehicle (the stages' extents come from its geoms).
    """
    k = slice(None, None, RELATIVE_STRIDE)  # the extents need no more than the paths drawn
    payload = tr["payload_pos"][k, world]
    chute = to_body(tr["payload_quat"][k, world], tr["chute_pos"][k, world] - payload)
    paths = np.vstack([tr[f"{s}_pos"][k, world] - tr["booster_pos"][0, world] for s in STAGES])
    return {
        "payload": eye_for(np.vstack([chute, stage_box(vehicle, "payload")]), PAYLOAD_VIEW_MIN_M),
        "booster": eye_for(stage_box(vehicle, "booster"), BOOSTER_VIEW_MIN_M),
        "inertial": eye_for(paths, 1.0),
    }


def _events(
    t: np.ndarray, tr: dict[str, np.ndarray], result: RunResult, world: int, t_release_s: float
) -> list[tuple[float, str, str]]:
    """The run's events as (time after release s, text, level), time-ordered.

    Clamp release, bag ejection, line stretch and disreef come from the trace's
    released/ejected/phase transitions (sample resolution); spring stroke end and
    a failure from the result.
    """
    out: list[tuple[float, str, str]] = []

    def first(mask: np.ndarray) -> int | None:
        idx = np.flatnonzero(mask)
        return int(idx[0]) if idx.size else None

    released = tr["released"][:, world].astype(bool)
    ejected = tr["ejected"][:, world].astype(bool)
    phase = tr["phase"][:, world].astype(int)
    names = parachute.PHASE_NAMES
    for mask, text in (
        (released, "clamp release"),
        (ejected, f"bag ejection: parachute phase '{names[parachute.BAG]}'"),
        (phase >= parachute.REEFED, f"line stretch: canopy phase '{names[parachute.REEFED]}'"),
        (phase >= parachute.FULL, f"disreef: canopy phase '{names[parachute.FULL]}'"),
    ):
        k = first(mask)
        if k is not None:
            out.append((float(t[k]), text, rr.TextLogLevel.INFO))
    stroke = float(result.stroke_end_s[world])
    if np.isfinite(stroke):
        out.append((stroke, "spring stroke end", rr.TextLogLevel.INFO))
    if bool(result.failed[world]):
        t_fail = float(result.fail_time_s[world]) - t_release_s
        out.append((t_fail, f"world failed: {result.fail_reason[world]}", rr.TextLogLevel.ERROR))
    out.sort(key=lambda e: e[0])
    return out


def write_recording(
    path: str | Path,
    result: RunResult,
    vehicle: Vehicle,
    scenario: Scenario,
    *,
    world: int = 0,
    application_id: str = "sepmj",
    frames: list[tuple[float, np.ndarray]] | None = None,
    recording_name: str | None = None,
    sinks: Sequence[rr.FileSink | rr.GrpcSink | rr.GrpcServerSink] = (),
    with_blueprint: bool = True,
) -> Path:
    """Write one world of a traced run to an .rrd file.

    Args:
        path: the .rrd file to write (its folder is created; an existing file is replaced).
        result: a run made with `trace=True`.
        vehicle: the run's compiled vehicle (geometry is read from vehicle.model).
        scenario: the run's scenario (safe distance, release time).
        world: which world of the batch to record.
        application_id: the Rerun application id (the viewer keys blueprints on it).
        frames: rendered key frames, (time after release s, (H, W, 3) uint8) each,
            logged as images under `video/keyframe` (see `sepmj.views.render`).
        recording_name: the name the viewer lists the recording by (default:
            "separation: <scenario name>[, world k]").
        sinks: live Rerun sinks (a viewer over gRPC, see `sepmj.views.live`) that
            get the same stream as the file.
        with_blueprint: store `default_blueprint()` in the file (False for a
            recording whose chunks go into another, as the campaign's worst sample).

    Returns:
        The path written, once the file is complete (flushed and closed).

    Raises:
        ValueError: the result has no trace, or world is out of range.
    """
    if result.trace is None:
        raise ValueError("the result has no trace: run the engine with trace=True")
    # A diverged world's last samples can hold values beyond float32 (Rerun's
    # 3D type): show them as missing rather than overflowing.
    tr = {
        k: np.where(np.abs(a) < 1e30, a, np.nan) if a.dtype.kind == "f" else a
        for k, a in result.trace.arrays().items()
    }
    t = np.asarray(tr["t_s"], dtype=float)
    n_world = tr["d_rel"].shape[1]
    if not 0 <= world < n_world:
        raise ValueError(f"world {world} is out of range: the run has {n_world} worlds")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    times = [rr.TimeColumn(TIMELINE, duration=durations(t))]
    origin = np.asarray(tr["booster_pos"][0, world], dtype=float)

    blueprint = None
    if with_blueprint:
        stroke_s = float(result.stroke_end_s[world])
        blueprint = default_blueprint(
            eyes=view_eyes(tr, world, vehicle),
            spring_window_s=(-0.01, max(SPRING_WINDOW_S, 3.0 * stroke_s)),
            video=bool(frames),
        )
    rec = rr.RecordingStream(application_id, recording_id=uuid.uuid4())
    if sinks:
        rec.set_sinks(rr.FileSink(path), *sinks, default_blueprint=blueprint)
    else:
        rec.save(path, default_blueprint=blueprint)
    try:
        if recording_name is None:
            recording_name = f"separation: {scenario.name}" + (f", world {world}" if world else "")
        rec.send_recording_name(recording_name)
        for t_f, img in frames or ():
            rec.set_time(TIMELINE, duration=float(t_f))
            rec.log("video/keyframe", rr.Image(img).compress(jpeg_quality=90))
        # ---------------------------------------------------- static scene
        rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        rec.log("world", rr.AnyValues(origin_m=origin), static=True)
        log_geometry(rec, vehicle)
        for stage in STAGES:
            pos = tr[f"{stage}_pos"][:, world] - origin
            rec.log(
                f"world/trajectory/{stage}",
                rr.LineStrips3D(
                    [pos], colors=[STAGE_RGB[stage]], radii=rr.components.Radius.ui_points(1.5)
                ),
                static=True,
            )

        # ---------------------------------------------------- per sample 3D
        for stage in STAGES:
            rec.send_columns(
                f"world/{stage}",
                indexes=times,
                columns=rr.Transform3D.columns(
                    translation=tr[f"{stage}_pos"][:, world] - origin,
                    quaternion=xyzw(tr[f"{stage}_quat"][:, world]),
                ),
            )
        # The relative motion, in each stage's body frame (the stage views' frame).
        keep = np.unique(np.r_[np.arange(0, len(t), RELATIVE_STRIDE), len(t) - 1])
        for stage, other in (("payload", "booster"), ("booster", "payload")):
            rel = to_body(
                tr[f"{stage}_quat"][keep, world],
                tr[f"{other}_pos"][keep, world] - tr[f"{stage}_pos"][keep, world],
            )
            rec.log(
                f"world/{stage}/relative/{other}",
                rr.LineStrips3D(
                    [rel], colors=[STAGE_RGB[other]], radii=rr.components.Radius.ui_points(1.5)
                ),
                static=True,
            )
        chute = tr["chute_pos"][:, world] - origin
        # radius of a disc of area S*C_D: grows from the bag to the open canopy
        r_chute = np.maximum(
            np.sqrt(np.maximum(tr["chute_cd_s"][:, world], 0.0) / np.pi), CHUTE_MIN_RADIUS_M
        )
        rec.log("world/chute", rr.Points3D.from_fields(colors=[CHUTE_RGB]), static=True)
        rec.send_columns(
            "world/chute",
            indexes=times,
            columns=rr.Points3D.columns(positions=chute, radii=r_chute),
        )
        attach = tr["riser_attach"][:, world] - origin
        rec.log(
            "world/riser",
            rr.LineStrips3D.from_fields(colors=[CHUTE_RGB], radii=[0.01]),
            static=True,
        )
        rec.send_columns(
            "world/riser",
            indexes=times,
            columns=rr.LineStrips3D.columns(strips=np.stack([attach, chute], axis=1)),
        )

        # ---------------------------------------------------- time series
        for entity, (key, name, rgb, scale) in SERIES.items():
            rec.log(entity, rr.SeriesLines(names=name, colors=[rgb], widths=1.5), static=True)
            rec.send_columns(
                entity,
                indexes=times,
                columns=rr.Scalars.columns(scalars=np.asarray(tr[key][:, world], float) * scale),
            )
        safe = float(scenario.analysis.safe_distance_m)
        rec.log(
            SAFE_PATH,
            rr.SeriesLines(names="safe distance [m]", colors=[(200, 40, 40)], widths=1.0),
            static=True,
        )
        rec.send_columns(
            SAFE_PATH,
            indexes=[rr.TimeColumn(TIMELINE, duration=durations(t[[0, -1]]))],
            columns=rr.Scalars.columns(scalars=[safe, safe]),
        )

        # ---------------------------------------------------- events
        t_release = float(scenario.clamp.release_time_s)
        events = _events(t, tr, result, world, t_release)
        if events:
            rec.send_columns(
                "events",
                indexes=[
                    rr.TimeColumn(TIMELINE, duration=durations(np.array([e[0] for e in events])))
                ],
                columns=rr.TextLog.columns(
                    text=[e[1] for e in events], level=[str(e[2]) for e in events]
                ),
            )
    finally:
        rec.flush()
        rec.disconnect()  # drops the file sink: footer written, file closed
    return path
