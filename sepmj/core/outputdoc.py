# ruff: noqa: E501  (a table of descriptions: one entry a line reads best)
"""What each output file is, and what each of its keys means: the data the output
reference page (docs/reference/outputs.md, `tools/gen_reference.py`) is made of.

A key is a dotted path into a JSON file (`[]`: each element of a list of
objects) or a CSV column. `<name>` stands for one or more path segments whose
names vary: an analysis time, a table axis, a dispersed parameter's path, a
quantity. tests/test_docs_commands.py runs the tutorial and the how-to guides and
fails when a file they write, or a key in it, matches no entry here.
"""

from __future__ import annotations

import re
from pathlib import Path

from sepmj.core.outputdoc_studies import STUDY_FILES
from sepmj.core.outputkeys import (
    _TABLES_SUMMARY,
    OutputFile,
)

OUTPUTS: tuple[OutputFile, ...] = (
    OutputFile(
        "summary.json",
        "`sepmj simulate` (booster / payload format)",
        "One run's numbers: the distances at each analysis time, the clearance, "
        "recontact, when the safe distance was reached, the events. Times count from "
        "clamp release. `notes` says what each quantity is.",
        {
            "scenario": "the scenario's name",
            "description": "its description",
            "engine": "the engine that flew the run: `two-stage` or `general`",
            "engine_note": "only when the overrides moved a vehicle-format file to the other engine than the file alone: which, and why (also printed on stderr)",
            "analysis_times[].t_after_release_s": "an analysis time",
            "analysis_times[].d_rel_m": "d_rel, CG to CG (paper Eq. 5.12), there",
            "analysis_times[].rel_pos_m.<axis>": "the payload's CG relative to the booster's, x, y, z, launch-site frame",
            "analysis_times[].safe": "d_rel ≥ the safe distance",
            "analysis_times[].clearance_m": "the surface-to-surface clearance",
            "analysis_times[].rel_angle_deg": "the angle between the stages' body x axes",
            "analysis_times[].rel_rate_deg_s": "the magnitude of their relative angular velocity",
            "safe_distance_m": "the safe distance",
            "min_clearance_m": "the smallest clearance (refined between steps)",
            "min_clearance_time_s": "when",
            "min_clearance_after_stroke_m": "the smallest clearance after the spring stroke",
            "min_clearance_after_stroke_time_s": "when",
            "recontact": "the clearance fell back to the recontact threshold after opening",
            "clearance_windows": "the minimum clearance over each `analysis.clearance_windows_s` window",
            "clearance_windows[].<field>": "a window's bounds, its minimum clearance and its time",
            "t_reach.<name>.distance_m": "a distance to reach (`safe`, and each `analysis.reach_distances_m`)",
            "t_reach.<name>.t_s": "when d_rel first reached it (null: never within the run)",
            "spring_stroke_end_s": "when the spring stroke ended",
            "line_stretch_s": "line stretch: the riser first taut",
            "mach_at_separation": "the Mach number at separation",
            "payload_axial_force_at_separation_n": "the payload's aerodynamic axial force at separation, N",
            "failed": "the run diverged",
            "fail_reason": "why (empty when it did not)",
            **_TABLES_SUMMARY,
            "notes.<quantity>": "what each quantity above is",
            "replay.from": "`simulate --from DIR --sample K | --worst`: the campaign directory",
            "replay.sample": "the sample's index",
            "replay.inputs.<param>": "its inputs",
            "replay.reproduces_stored_outputs_exactly": "the replay gave the stored outputs bit for bit",
            "design_point.from": "`simulate --from DIR --design-point`: the reliability directory",
            "design_point.inputs.<param>": "the design point's inputs",
        },
    ),
    OutputFile(
        "summary.json",
        "`sepmj simulate` (vehicle format)",
        "A vehicle run's numbers: each body, each pair's distances, each mechanism's release.",
        {
            "scenario": "the scenario's name",
            "description": "its description",
            "engine": "the engine that flew the run: `two-stage` or `general`",
            "engine_note": "only when the overrides moved a vehicle-format file to the other engine than the file alone: which, and why (also printed on stderr)",
            "format": "`vehicle`",
            "earth": "the Earth model (flat or wgs84)",
            "end_s": "when the run ended, s from its start",
            "failed": "the run diverged",
            "fail_reason": "why (empty when it did not)",
            "fail_time_s": "when (null when it did not)",
            "bodies[].name": "each body's name",
            "bodies[].dof": "6 or 3",
            "bodies[].mass_kg": "its mass",
            "bodies[].final.<field>": "its final state: t_s, pos_m, vel_m_s (launch-site frame), mach",
            "pairs[].name": "each sensed pair, `a-b`",
            "pairs[].a": "its first body",
            "pairs[].b": "its second body",
            "pairs[].analysis_times_s": "the analysis times, s on the clock of times_relative_to",
            "pairs[].times_relative_to": "`run` (times from the run's start) or `open` (from the pair's opening)",
            "pairs[].d_rel_m": "d_rel (CG to CG) at each analysis time",
            "pairs[].clearance_at_m": "the clearance at each analysis time",
            "pairs[].rel_angle_deg": "the angle between the two bodies' x axes at each analysis time, deg in [0, 180]",
            "pairs[].rel_rate_deg_s": "their relative angular rate there, deg/s (world frame)",
            "pairs[].t_reach": "when d_rel first reached each `analysis.reach_distances_m`",
            "pairs[].t_reach[].<field>": "its distance_m and time t_s, s from the run's start (null: never)",
            "pairs[].d_rel_end_m": "d_rel at the end",
            "pairs[].clearance_end_m": "the clearance at the end",
            "pairs[].min_clearance_m": "the clearance minimum after the pair opened (refined between steps)",
            "pairs[].min_clearance_time_s": "when, s from the run's start",
            "pairs[].opened_time_s": "when the pair opened: no mechanism joins its bodies, its clearance beyond the recontact threshold",
            "pairs[].clearance_windows": "the minimum clearance over each `analysis.clearance_windows_s` window",
            "pairs[].clearance_windows[].<field>": "a window's bounds t0_s, t1_s (on the pair's clock), its minimum clearance and its time (s from the run's start; null: the run does not reach it)",
            "pairs[].recontact": "the clearance fell back to the threshold after opening",
            "pairs[].recontact_threshold_m": "the threshold",
            "pairs[].safe_distance_m": "the pair's safe distance in this run (a dispersed one: the sample's)",
            "pairs[].safe_measure": "d_rel or clearance",
            "pairs[].d_rel_reference": "where d_rel is measured on each body: structure (its CG as flown) or with_stowed (a carrier's CG with its stowed parachutes)",
            "pairs[].t_reach_safe_s": "when safe_measure reached the safe distance (null: never)",
            "releases_s.<mechanism>": "each weld's, joint's and parachute's release (or ejection) time",
            "events_s.stroke_end": "each spring's stroke end (below); empty when the vehicle has no spring",
            "events_s.stroke_end.<spring>": "when each spring reached its free length (its push ends), s (null: never)",
            "events_s.line_stretch": "each parachute's line stretch (below); empty when the vehicle has no parachute",
            "events_s.line_stretch.<parachute>": "when each parachute's riser first went taut, s (null: never)",
            "tables_outside_grid": "per table axis (below); empty when no body has tables or the atmosphere is off",
            **_TABLES_SUMMARY,
            "replay.from": "`simulate --from DIR --sample K | --worst`: the campaign directory",
            "replay.sample": "the sample's index",
            "replay.inputs.<param>": "its inputs",
            "replay.worst.chosen_by": "`--worst`: the samples column it chose by, `any.min_clearance_m` (each sample's smallest minimum clearance of any pair)",
            "replay.worst.value_m": "the smallest value of that column over the good samples",
            "replay.worst.failed_excluded": "the failed samples left out",
            "replay.worst.samples_sharing_the_value": "how many good samples share it (more than 1: the first is replayed, with a warning)",
            "design_point.from": "`simulate --from DIR --design-point`: the reliability directory",
            "design_point.inputs.<param>": "the design point's inputs",
        },
    ),
    OutputFile(
        "trajectory.csv",
        "`sepmj simulate`",
        "One row per trace time; every column is listed in `sepmj/views/trajectory.py`. "
        "The booster / payload format writes it for booster, payload and chute and the pair "
        "booster-payload, its t_s the time after clamp release and the payload's position "
        "its stage CG (with the stowed parachute), the point d_rel is measured to.",
        {
            "t_s": "time, s from the run's start (booster / payload format: after release)",
            "<body>.<state>": (
                "each body's position x_m, y_m, z_m and velocity vx_m_s ... (launch-site "
                "frame), attitude yaw_deg, pitch_deg, roll_deg (3-2-1) and quaternion "
                "qw ... qz, body rates p_deg_s, q_deg_s, r_deg_s, Mach and q"
            ),
            "<pair>.d_rel_m": "each pair's CG-to-CG distance",
            "<pair>.clearance_m": "each pair's surface-to-surface clearance",
        },
    ),
    OutputFile("vehicle.xml", "`sepmj simulate` (vehicle format)", "The generated MJCF model."),
    OutputFile(
        "separation.rrd",
        "`sepmj simulate`",
        "The run's Rerun recording: the geometry moving in 3D, every time series, the "
        "events and an embedded blueprint ([Seeing the separation](../explanation/seeing.md)).",
    ),
    OutputFile(
        "relative_distance.png",
        "`sepmj simulate`",
        "d_rel and clearance against time, with the safe line.",
    ),
    OutputFile(
        "inertial_positions.png",
        "`sepmj simulate`",
        "Downrange against altitude of both stages and the parachute.",
    ),
    OutputFile(
        "pair_distances.png",
        "`sepmj simulate` (vehicle format)",
        "Each pair's d_rel and clearance against time.",
    ),
    OutputFile("trajectories.png", "`sepmj simulate` (vehicle format)", "Every body's path."),
    *STUDY_FILES,
    OutputFile("<name>.mp4", "`sepmj render`", "The video (H.264); `.gif` also works."),
    OutputFile("<time>s_<event>.png", "`sepmj render --keyframes DIR`", "One frame per event."),
    OutputFile(
        "<time>s.png", "`sepmj render --keyframe-at S`", "The frame at S s after separation."
    ),
)


def _regex(pattern: str) -> re.Pattern:
    parts = re.split(r"(<[^>]+>)", pattern)
    return re.compile("".join(".+" if p.startswith("<") else re.escape(p) for p in parts) + r"\Z")


def entries(path: Path) -> list[OutputFile]:
    """The entries a file's path matches (by its name, or its path's tail)."""
    out = []
    for o in OUTPUTS:
        n = o.file.count("/") + 1
        tail = "/".join(Path(path).parts[-n:])
        if _regex(o.file).match(tail):
            out.append(o)
    return out


def documented(path: Path, key: str) -> bool:
    """Whether a key (or column) of the file at path matches a documented pattern."""
    return any(_regex(k).match(key) for o in entries(path) for k in o.keys)
