"""`sepmj render`: headless MP4/GIF and PNG key frames of one separation."""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path

from sepmj.cli.common import (
    check_writable,
    run_inputs,
    sample_args,
    scenario_arg,
    set_arg,
)
from sepmj.core.errors import SepmjError


def add_parser(sub) -> None:
    p = sub.add_parser(
        "render",
        help="render the separation headless to MP4 or GIF (and PNG key frames)",
        description="Render one separation offline with MuJoCo's Renderer (MUJOCO_GL=egl, "
        "falling back to osmesa; a MUJOCO_GL you set is used alone): a wide view that "
        "zooms with the separation, close-ups following the booster, the payload and the "
        "parachute, and a HUD with time, event, d_rel, clearance, Mach, q and a d_rel strip "
        "chart. Exit code 2 on bad input or if no GL backend works.",
    )
    scenario_arg(p)
    p.add_argument(
        "--out",
        default="separation.mp4",
        metavar="FILE",
        help="video to write, .mp4 or .gif (default: ./separation.mp4)",
    )
    set_arg(p)
    p.add_argument("--width", type=int, default=1280, help="frame width in pixels (even)")
    p.add_argument("--height", type=int, default=720, help="frame height in pixels (even)")
    p.add_argument("--fps", type=float, default=30.0, help="frames per second of sim time")
    p.add_argument(
        "--start",
        type=float,
        default=None,
        metavar="S",
        help="window start, s after separation (default: the run's start)",
    )
    p.add_argument(
        "--end",
        type=float,
        default=None,
        metavar="S",
        help="window end, s after separation (default: the run's end)",
    )
    p.add_argument("--keyframes", metavar="DIR", help="also write one PNG per event to DIR")
    p.add_argument(
        "--keyframe-at",
        type=float,
        action="append",
        default=[],
        metavar="S",
        help="also write the frame at S s after separation to the --keyframes DIR (repeatable)",
    )
    sample_args(p, "render")
    p.add_argument(
        "--compare-nominal",
        action="store_true",
        help="with --from: the sample (left) beside the campaign's nominal run (right), "
        "on the same clock",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar or summary")
    p.set_defaults(func=run)


def _inputs(args: argparse.Namespace, spec) -> tuple:
    """Check everything that can be wrong before any work: (scenario, overrides, k)."""
    spec.check()
    out = Path(args.out)
    if out.suffix.lower() not in (".mp4", ".gif"):
        raise SepmjError(f"--out {out}: must end in .mp4 or .gif")
    if args.compare_nominal and not args.from_dir:
        raise SepmjError(
            "--compare-nominal shows a Monte Carlo sample beside its campaign's nominal run: "
            "give --from MC_DIR with --sample K or --worst"
        )
    if args.keyframe_at and not args.keyframes:
        raise SepmjError("--keyframe-at S writes into the --keyframes DIR: give --keyframes too")
    for t in args.keyframe_at:
        if not math.isfinite(t):
            raise SepmjError(f"--keyframe-at {t}: must be a finite time in seconds")
    sc, ov, k, _stored = run_inputs(args)
    check_writable(out.parent if str(out.parent) else Path("."))
    if args.keyframes:
        check_writable(Path(args.keyframes))
    return sc, ov, k


def _label(args: argparse.Namespace, k: int | None) -> str:
    """The run's name on the frame: a campaign sample, a design point, or none."""
    if getattr(args, "design_point", False):
        return "DESIGN POINT"
    if k is None:
        return ""
    return f"SAMPLE {k}" + (" (worst clearance)" if args.worst else "")


def _traced(sc, ov):
    from sepmj.sim import engine

    eng = engine.Engine(sc, 1, ov, nthread=1)
    res = eng.run(trace=True)
    return eng.vehicle, res.trace.arrays()


def run(args: argparse.Namespace) -> int:
    from sepmj.views import render

    spec = render.RenderSpec(args.width, args.height, args.fps, args.start, args.end)
    sc, ov, k = _inputs(args, spec)
    out = Path(args.out)
    from sepmj.core.vschema import VehicleScenario

    if isinstance(sc, VehicleScenario):
        return _render_vehicle(args, sc, out)
    safe = sc.analysis.safe_distance_m
    vehicle, tr = _traced(sc, ov)
    if args.compare_nominal:
        label = _label(args, k)
        rr = render.CompareRenderer(
            (vehicle, tr, label), (*_traced(sc, {}), "NOMINAL"), spec, safe_distance_m=safe
        )
    else:
        label = _label(args, k)
        rr = render.SeparationRenderer(vehicle, tr, spec, label=label, safe_distance_m=safe)
    times = render.frame_times(tr["t_s"], spec)
    bar = None
    if not args.quiet:
        from sepmj.exec.progress import Progress

        bar = Progress(len(times), label="render")
    tmp = out.with_name(f".{out.stem}.partial{out.suffix}")
    try:
        out.parent.mkdir(parents=True, exist_ok=True)  # checked writable above
    except OSError as e:
        raise SepmjError(f"cannot create the directory of --out {out}: {e.strerror}") from None
    try:
        n = render.write_video(
            tmp,
            (rr.frame(t) for t in times),
            spec.fps,
            (spec.width, spec.height),
            progress=(lambda i: bar.add(1)) if bar else None,
        )
        os.replace(tmp, out)
        written = [out]
        if args.keyframes:
            from PIL import Image

            kdir = Path(args.keyframes)
            kdir.mkdir(parents=True, exist_ok=True)
            stills = [
                (t, f"{t:07.3f}s_{n.replace(' ', '_')}") for n, t in render.event_times(tr).items()
            ]
            t0, t1 = float(tr["t_s"][0]), float(tr["t_s"][-1])
            stills += [(min(max(t, t0), t1), f"{t:07.3f}s") for t in args.keyframe_at]
            for t, stem in stills:
                f = kdir / f"{stem}.png"
                Image.fromarray(rr.frame(t)).save(f)
                written.append(f)
    finally:
        if bar:
            bar.close()
        rr.close()
        if tmp.exists():
            tmp.unlink()
    if not args.quiet:
        print(
            f"rendered {n} frames of scenario '{sc.name}' "
            f"at {spec.fps:g} fps ({n / spec.fps:.2f} s), "
            f"{spec.width}x{spec.height}"
            + (", sample beside nominal" if args.compare_nominal else "")
            + f", MUJOCO_GL={os.environ.get('MUJOCO_GL')}: "
            + ", ".join(map(str, written))
        )
    return 0


def _render_vehicle(args: argparse.Namespace, sc, out: Path) -> int:
    """A vehicle scenario: every body drawn from its MJCF geometry, framed on
    the listed pairs (`sepmj.views.vehicle_video`)."""
    from sepmj.sim.nbody.engine import VehicleEngine
    from sepmj.views import vehicle, vehicle_video

    if args.from_dir or args.keyframes or args.compare_nominal or args.start is not None:
        from sepmj.cli.matrix import RENDER_PAPER

        raise SepmjError(RENDER_PAPER)
    res = VehicleEngine(sc, 1).run(trace=True)
    model, bodies, pairs, trace, events = vehicle.from_result(res)
    vehicle_video.render_vehicle_video(
        out, model, bodies, pairs, trace, events, fps=args.fps, width=args.width,
        height=args.height, duration_s=args.end,
    )  # fmt: skip
    if not args.quiet:
        print(f"rendered scenario '{sc.name}' ({len(bodies)} bodies): {out}")
    return 0
