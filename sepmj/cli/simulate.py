"""`sepmj simulate`: one separation to a Rerun recording, summary and plots."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from sepmj.cli.common import (
    DEFAULT_OUT,
    Staging,
    check_live,
    check_writable,
    run_inputs,
    sample_args,
    scenario_arg,
    set_arg,
)


def add_parser(sub) -> None:
    p = sub.add_parser(
        "simulate",
        help="run one separation and write a Rerun recording, summary and plots",
        description="Simulate one separation. Writes DIR/separation.rrd (Rerun recording), "
        "DIR/summary.json, DIR/trajectory.csv (every body's state at every trace time) and "
        "the figures (booster / payload format: DIR/relative_distance.png and "
        "DIR/inertial_positions.png; vehicle format: DIR/vehicle.xml, the MJCF, and its "
        "figures), and prints a one-screen summary. Exit code 0 on success, 1 if the "
        "simulation diverged, 2 on bad input.",
    )
    scenario_arg(p)
    p.add_argument(
        "--out",
        default=DEFAULT_OUT,
        metavar="DIR",
        help=f"output directory, created if needed (default: ./{DEFAULT_OUT})",
    )
    set_arg(p)
    p.add_argument("--quiet", action="store_true", help="print nothing on success")
    sample_args(p, "replay")
    p.add_argument(
        "--frames",
        action="store_true",
        help="also render one key frame per event (headless GL, as `sepmj render`) into the "
        "recording, so one file shows both",
    )
    from sepmj.views.liveargs import add_live_args  # rerun itself loads when run

    add_live_args(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import contextlib
    import sys

    from sepmj.views import live

    # --stdout carries the recording: the text goes to stderr
    text_to = sys.stderr if getattr(args, "stdout", False) else sys.stdout
    with contextlib.redirect_stdout(text_to):
        return _run(args, live)


def _run(args: argparse.Namespace, live) -> int:
    import numpy as np

    from sepmj.api.simulation import run_simulation
    from sepmj.views import plots, record, summary, trajectory

    check_live(args)
    sc, ov, k, stored = run_inputs(args)
    out = Path(args.out)
    check_writable(out)
    from sepmj.core.vschema import VehicleScenario

    if isinstance(sc, VehicleScenario):
        return _run_vehicle(args, sc, out, live, ov, k, stored)
    sinks = live.live_sinks(args)
    sim = run_simulation(sc, ov)  # what sepmj.simulate() runs
    res, vehicle = sim.run, sim.model
    s = dict(sim.summary)
    if getattr(args, "design_point", False):
        s["design_point"] = {
            "from": str(args.from_dir),
            "inputs": {path: float(v[0]) for path, v in ov.items()},
        }
    if stored is not None:
        same = bool(
            np.array_equal(res.d_rel_m[0], stored["d_rel_m"], equal_nan=True)
            and np.array_equal(res.rel_pos_m[0], stored["rel_pos_m"], equal_nan=True)
            and np.array_equal(res.min_clearance_m[0], stored["min_clearance_m"], equal_nan=True)
            and bool(res.failed[0]) == bool(stored["failed"])
        )
        s["replay"] = {
            "from": str(args.from_dir),
            "sample": int(k),
            "inputs": {p: float(v[0]) for p, v in ov.items()},
            "reproduces_stored_outputs_exactly": same,
        }
    tr = res.trace.arrays()
    with Staging(out) as tmp:
        (tmp / "summary.json").write_text(json.dumps(s, indent=2) + "\n")
        trajectory.write_csv(res, tmp / "trajectory.csv")
        frames = None
        if args.frames:
            from sepmj.views import render

            rr_ = render.SeparationRenderer(vehicle, tr, render.RenderSpec(640, 360))
            try:
                frames = [(t, rr_.frame(t)) for t in render.event_times(tr, res).values()]
            finally:
                rr_.close()
        record.write_recording(tmp / "separation.rrd", res, vehicle, sc, frames=frames, sinks=sinks)
        plots.relative_distance(tr, tmp / "relative_distance.png", sc.analysis.safe_distance_m)
        plots.inertial_positions(tr, tmp / "inertial_positions.png")
    # a run that diverged says so instead (its last steps query anything)
    for line in [] if res.failed[0] else summary.table_warnings(s["tables_outside_grid"]):
        print(line, file=sys.stderr)
    if not args.quiet:
        print(summary.format_text(s))
        if "design_point" in s:
            print(f"  replayed the design point of {s['design_point']['from']}")
        if "replay" in s:
            r = s["replay"]
            print(
                f"  replayed sample {r['sample']} of {r['from']}: reproduces the stored "
                f"outputs exactly: {'yes' if r['reproduces_stored_outputs_exactly'] else 'NO'}"
            )
        print(
            f"  wrote {out}/: separation.rrd, summary.json, trajectory.csv, "
            "relative_distance.png, inertial_positions.png"
        )
    live.finish(args, out / "separation.rrd", sinks)
    return 1 if res.failed[0] else 0


def _run_vehicle(
    args: argparse.Namespace, sc, out: Path, live, ov=None, k=None, stored=None
) -> int:
    """A vehicle scenario: summary.json, trajectory.csv, vehicle.xml, the recording
    (with --frames, a rendered key frame per event; the live options as the paper
    format's) and the figures (`sepmj.views.vsummary`, `trajectory`,
    `vehicle_record`, `vehicle_plots`). ov: a campaign sample's or design point's
    inputs (--from); stored: {"worst": how --worst chose sample k} or None."""
    from sepmj.api.simulation import run_simulation
    from sepmj.views import summary, trajectory, vsummary

    sinks = live.live_sinks(args)
    sim = run_simulation(sc, ov)  # what sepmj.simulate() runs
    res = sim.run
    s = dict(sim.summary)
    inputs = {path: float(v[0]) for path, v in (ov or {}).items()}
    if getattr(args, "design_point", False):
        s["design_point"] = {"from": str(args.from_dir), "inputs": inputs}
    elif k is not None:
        s["replay"] = {"from": str(args.from_dir), "sample": int(k), "inputs": inputs}
        if stored and "worst" in stored:
            w = s["replay"]["worst"] = stored["worst"]
            if w["samples_sharing_the_value"] > 1:
                print(
                    f"warning: --worst: {w['samples_sharing_the_value']} good samples share "
                    f"the smallest {w['chosen_by']} ({w['value_m']:.6g} m); replaying the "
                    f"first, sample {k}",
                    file=sys.stderr,
                )
    written = ["summary.json", "trajectory.csv", "vehicle.xml"]
    with Staging(out) as tmp:
        (tmp / "summary.json").write_text(json.dumps(s, indent=2) + "\n")
        trajectory.write_csv(res, tmp / "trajectory.csv")
        (tmp / "vehicle.xml").write_text(res.compiled.text)
        written += _vehicle_views(res, tmp, frames=args.frames, sinks=sinks)
    # a run that diverged says so instead (its last steps query anything)
    for line in [] if res.failed[0] else summary.table_warnings(s["tables_outside_grid"]):
        print(line, file=sys.stderr)
    if not args.quiet:
        print(vsummary.format_text(s))
        print(f"  wrote {out}/: {', '.join(written)}")
    live.finish(args, out / "separation.rrd", sinks)
    return 1 if res.failed[0] else 0


def _vehicle_views(res, tmp: Path, *, frames: bool = False, sinks=()) -> list[str]:
    """The recording (with a key frame per event if frames) and figures of a
    vehicle run; the names written."""
    from sepmj.views import vehicle, vehicle_plots, vehicle_record

    model, bodies, pairs, trace, events = vehicle.from_result(res)
    safe = res.scenario.analysis.safe_distance_m
    stills = []
    if frames:
        from sepmj.views.vehicle_video import key_frames

        stills = key_frames(model, bodies, pairs, trace, events)
    vehicle_record.write_vehicle_recording(
        tmp / "separation.rrd", model, bodies, pairs, trace, events,
        title=res.scenario.name, safe_distance_m=safe, frames=stills, sinks=sinks,
    )  # fmt: skip
    # each pair's own safe distance (per world), on the axis of what it measures
    lines = [(p.safe_measure, float(r.safe_distance_m[0]))
             for p, r in zip(res.scenario.pairs, res.pairs, strict=True)]  # fmt: skip
    figs = vehicle_plots.write_vehicle_plots(
        tmp, bodies, pairs, trace, safe_distance_m=safe, title=res.scenario.name,
        safe_lines=lines,
    )  # fmt: skip
    return ["separation.rrd"] + [f.name for f in figs]
