"""The `sepmj` command line.

Every error a user can cause (bad scenario, bad option, missing file,
unwritable output) is reported as one paragraph on stderr with exit code 2 and
no traceback, and leaves no partial output behind.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import tempfile
from pathlib import Path

from sepmj.core.errors import SepmjError
from sepmj.exec.cluster import DEFAULT_CONNECT_TIMEOUT_S
from sepmj.uq.sweep import METHODS

DEFAULT_OUT = "sepmj-out"


def _check_writable(out: Path) -> None:
    """Fail early, before any work, if `out` cannot become a writable directory."""
    if out.exists() and not out.is_dir():
        raise SepmjError(f"output path {out} exists and is not a directory")
    probe = out
    while not probe.exists():
        if probe.parent == probe:
            break
        probe = probe.parent
    if not probe.is_dir():
        raise SepmjError(f"cannot create output directory {out}: {probe} is not a directory")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise SepmjError(f"output directory {out} is not writable (checked {probe})")


class _Staging:
    """Write outputs into a hidden directory, then move them into place together."""

    def __init__(self, out: Path) -> None:
        self.out = out

    def __enter__(self) -> Path:
        try:
            self.out.mkdir(parents=True, exist_ok=True)
            self.tmp = Path(tempfile.mkdtemp(prefix=".sepmj-partial-", dir=self.out))
        except OSError as e:
            raise SepmjError(f"cannot create output directory {self.out}: {e.strerror}") from None
        return self.tmp

    def __exit__(self, exc_type, exc, tb) -> None:
        try:
            if exc_type is None:
                for f in sorted(self.tmp.iterdir()):
                    os.replace(f, self.out / f.name)
        finally:
            shutil.rmtree(self.tmp, ignore_errors=True)


def _replay(args: argparse.Namespace):
    """Scenario, overrides and stored outputs of one Monte Carlo sample."""
    import numpy as np

    from sepmj.uq import campaign, uncertainty

    src = Path(args.from_dir)
    cfg = campaign.CampaignConfig.load(src)
    sc = campaign.campaign_scenario(src, cfg)
    table = campaign.load_samples(src)
    if args.worst:
        k = campaign.worst_sample(table)
        if k is None:
            raise SepmjError(f"{src}: every sample failed; no worst-clearance sample")
    else:
        k = args.sample
    if k is None or not 0 <= k < cfg.runs:
        raise SepmjError(f"--sample must be in [0, {cfg.runs - 1}]")
    params = uncertainty.resolve(sc)
    x = table["inputs"][k]
    ov = {q.path: np.array([x[i]]) for i, q in enumerate(params)}
    return (
        sc,
        ov,
        k,
        {key: table[key][k] for key in ("d_rel_m", "rel_pos_m", "min_clearance_m", "failed")},
    )


def cmd_simulate(args: argparse.Namespace) -> int:
    import numpy as np

    from sepmj.sim import engine
    from sepmj.views import plots, record, summary

    sc, ov, k, stored = _run_inputs(args)
    out = Path(args.out)
    _check_writable(out)
    eng = engine.Engine(sc, 1, ov, nthread=1)
    res = eng.run(trace=True)
    s = summary.summarize(res, sc)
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
    with _Staging(out) as tmp:
        (tmp / "summary.json").write_text(json.dumps(s, indent=2) + "\n")
        frames = None
        if args.frames:
            from sepmj.views import render

            rr_ = render.SeparationRenderer(eng.vehicle, tr, render.RenderSpec(640, 360))
            try:
                frames = [(t, rr_.frame(t)) for t in render.event_times(tr, res).values()]
            finally:
                rr_.close()
        record.write_recording(tmp / "separation.rrd", res, eng.vehicle, sc, frames=frames)
        plots.relative_distance(tr, tmp / "relative_distance.png", sc.analysis.safe_distance_m)
        plots.inertial_positions(tr, tmp / "inertial_positions.png")
    if not args.quiet:
        print(summary.format_text(s))
        if "replay" in s:
            r = s["replay"]
            print(
                f"  replayed sample {r['sample']} of {r['from']}: reproduces the stored "
                f"outputs exactly: {'yes' if r['reproduces_stored_outputs_exactly'] else 'NO'}"
            )
        print(
            f"  wrote {out}/: separation.rrd, summary.json, relative_distance.png, "
            "inertial_positions.png"
        )
    return 1 if res.failed[0] else 0


def cmd_init(args: argparse.Namespace) -> int:
    from sepmj.core import scenario

    dest = Path(args.path)
    if dest.is_dir():
        dest = dest / "paper.toml"
    if dest.exists() and not args.force:
        raise SepmjError(f"{dest} exists; use --force to overwrite it")
    src = scenario.packaged_scenario_path()
    try:
        dest.write_text(src.read_text(encoding="utf-8"), encoding="utf-8")
    except OSError as e:
        raise SepmjError(f"cannot write {dest}: {e.strerror}") from None
    print(f"wrote {dest} (the paper case; edit it and run `sepmj simulate {dest}`)")
    return 0


def _print_stats(st: dict) -> None:
    print(f"{st['method'].upper()} of {st['scenario']}: {st['runs']} runs, {st['failed']} failed")
    print(f"  {'output':10s} {'t':>6s} {'E-3s':>9s} {'E':>9s} {'E+3s':>9s} {'sigma':>8s}")
    for name, per_t in st["outputs"].items():
        for t, o in per_t.items():
            print(
                f"  {name:10s} {t:>5s}s {o['minus3sigma']:9.3f} {o['mean']:9.3f} "
                f"{o['plus3sigma']:9.3f} {o['std']:8.3f}"
            )
    for t, p in st["p_unsafe"].items():
        ci = f" [{p['ci95'][0]:.3g}, {p['ci95'][1]:.3g}]" if "ci95" in p else ""
        print(f"  P(d_rel < safe distance) at +{t} s: {p['p']:.3g}{ci}")
    if "p_recontact" in st:
        p = st["p_recontact"]
        if p["p"] is None:
            print("  P(recontact): not measured")
        elif "ci95" in p:
            print(f"  P(recontact): {p['p']:.3g} [{p['ci95'][0]:.3g}, {p['ci95'][1]:.3g}]")
        else:
            print(f"  P(recontact): {p['p']:.3g} (normal approximation)")


def cmd_fosm(args: argparse.Namespace) -> int:
    from sepmj.core import scenario
    from sepmj.uq import campaign
    from sepmj.views import uqplots

    sc = scenario.load(args.scenario, args.set)
    out = Path(args.out)
    _check_writable(out)
    st = campaign.run_fosm(sc, nthread=args.threads)
    with _Staging(out) as tmp:
        (tmp / "stats.json").write_text(json.dumps(st, indent=2) + "\n")
        uqplots.fosm_figures(tmp, st, sc.analysis.safe_distance_m)
    if not args.quiet:
        _print_stats(st)
        print(f"  wrote {out}/: stats.json, envelope.png, importance.png")
    return 0


def _cluster(args: argparse.Namespace):
    """The Dask client of --scheduler / --workers (a context manager; None without them)."""
    from sepmj.exec import cluster

    return cluster.open_client(
        scheduler=args.scheduler, workers=args.workers, connect_timeout_s=args.connect_timeout
    )


def cmd_mc(args: argparse.Namespace) -> int:
    from sepmj.core import scenario
    from sepmj.uq import campaign

    if args.resume:
        if args.scenario or args.set or args.out != DEFAULT_MC_OUT:
            raise SepmjError("--resume DIR continues a campaign: give no SCENARIO, --set or --out")
        out = Path(args.resume)
        campaign.CampaignConfig.load(out)
    else:
        base = scenario.load(args.scenario, args.set)
        u = base.uncertainty
        out = Path(args.out)
        _check_writable(out)
        runs = args.runs if args.runs is not None else u.mc_runs
        seed = args.seed if args.seed is not None else u.seed
        chunk = args.chunk_size if args.chunk_size is not None else u.chunk_size
        campaign.check_new(out, base, runs, chunk)
    progress = not (args.no_progress or args.quiet)
    try:
        # Connect first: an unreachable scheduler must leave nothing behind.
        with _cluster(args) as client:
            if not args.resume:
                campaign.prepare(out, args.scenario, args.set, "mc", runs, seed, chunk)
            campaign.run_mc(out, threads=args.threads, progress=progress, client=client)
    except KeyboardInterrupt:
        if not (out / campaign.CONFIG).exists():
            raise
        print(
            f"sepmj: interrupted; finished chunks are kept in {out}. "
            f"Resume with: sepmj mc --resume {out}",
            file=sys.stderr,
        )
        return 130
    if args.rrd:
        from sepmj.views.campaign_record import write_campaign_recording

        write_campaign_recording(out / "campaign.rrd", out)
    if not args.quiet:
        _print_stats(json.loads((out / "stats.json").read_text()))
        print(
            f"  wrote {out}/: samples.npz, samples.csv, stats.json, convergence.png, "
            "histograms.png, payload_drag_pdf.png, envelope.png"
        )
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    from sepmj.uq import sweep

    if args.target is not None and not 0 < args.target < 1:
        raise SepmjError("--target must be a probability in (0, 1)")
    if args.resume:
        if args.scenario or args.set or args.grid or args.out != DEFAULT_SWEEP_OUT:
            raise SepmjError(
                "--resume DIR continues a sweep: give no SCENARIO, --set, --grid or --out"
            )
        if any(v is not None for v in (args.method, args.runs, args.seed, args.chunk_size)):
            raise SepmjError(
                "--resume DIR continues a sweep: give no --method, --runs, --seed or --chunk-size"
            )
        out = Path(args.resume)
        sweep.SweepConfig.load(out)
        cfg = None
    else:
        from sepmj.core import scenario

        method = args.method or "fosm"
        if method == "fosm" and any(v is not None for v in (args.runs, args.seed, args.chunk_size)):
            raise SepmjError("--runs, --seed and --chunk-size apply to --method mc only")
        axes = sweep.parse_grid(args.grid)
        out = Path(args.out)
        _check_writable(out)
        runs = seed = chunk = None
        if method == "mc":
            u = scenario.load(args.scenario, args.set).uncertainty
            runs = args.runs if args.runs is not None else u.mc_runs
            seed = args.seed if args.seed is not None else u.seed
            chunk = args.chunk_size if args.chunk_size is not None else u.chunk_size
        cfg = sweep.SweepConfig(method, axes, tuple(args.set), runs, seed, chunk)
        sweep.check_new(out, args.scenario, cfg)
    progress = not (args.no_progress or args.quiet)
    try:
        # Connect first: an unreachable scheduler must leave nothing behind.
        with _cluster(args) as client:
            if cfg is not None:
                sweep.prepare(out, args.scenario, cfg)
            stats = sweep.run(out, client=client, threads=args.threads, progress=progress)
    except KeyboardInterrupt:
        if not (out / sweep.CONFIG).exists():
            raise
        print(
            f"sepmj: interrupted; finished points and chunks are kept in {out}. "
            f"Resume with: sepmj sweep --resume {out}",
            file=sys.stderr,
        )
        return 130
    result = sweep.summarize(out, stats, args.target)
    sweep.write_outputs(out, result)
    if not args.quiet:
        _print_sweep(result)
        print(f"  wrote {out}/: sweep.json, sweep.csv, p_unsafe.png (points in {out}/points/)")
    return 0


def _print_sweep(result: dict) -> None:
    keys = [a["key"] for a in result["grid"]]
    times = [f"{t:g}" for t in result["analysis_times_s"] or []]
    n = len(result["points"])
    print(f"sweep ({result['method'].upper()}) of {result['scenario']}: {n} grid points")
    head = "  " + " ".join(f"{k:>24s}" for k in keys)
    head += "".join(f" {'P(unsafe)@' + t:>14s}" for t in times) + f" {'P(recontact)':>13s}"
    print(head)
    for r in result["points"]:
        line = "  " + " ".join(f"{r['values'][k]:24g}" for k in keys)
        if not r["ok"]:
            print(line + f"  failed: {r['error']}")
            continue
        for t in times:
            p = r["p_unsafe"][t]["p"]
            line += f" {p:14.3g}" if p is not None else f" {'-':>14s}"
        pr = r["p_recontact"]["p"]
        line += f" {pr:13.3g}" if pr is not None else f" {'-':>13s}"
        if r["meets_target"] is not None:
            line += "  meets target" if r["meets_target"] else ""
        print(line)
    tg = result["target"]
    if tg is not None:
        ok = tg["meeting"]
        print(f"  target P <= {tg['p']:g} ({tg['criterion']}):")
        print(f"  {len(ok)} of {n} points meet it" + (f": {ok}" if ok else ""))


def cmd_compare(args: argparse.Namespace) -> int:
    from sepmj.views import report, uqplots

    fosm, mc = report.load_stats(Path(args.fosm_dir)), report.load_stats(Path(args.mc_dir))
    c = report.compare(fosm, mc)
    out = Path(args.out)
    _check_writable(out)
    with _Staging(out) as tmp:
        uqplots.envelope(
            tmp / "envelope_compare.png",
            mc["grid"],
            15.0,
            "E and E ± 3σ of d_rel: Monte Carlo (band) and FOSM",
            other=fosm["grid"],
            other_label="FOSM",
        )
        (tmp / "comparison.json").write_text(json.dumps(c, indent=2) + "\n")
        (tmp / "report.md").write_text(report.markdown(c, fosm, mc, ["envelope_compare.png"]))
    if not args.quiet:
        print((out / "report.md").read_text())
    return 0


DEFAULT_MC_OUT = "sepmj-mc"
DEFAULT_SWEEP_OUT = "sepmj-sweep"


def cmd_record(args: argparse.Namespace) -> int:
    from sepmj.views.campaign_record import write_campaign_recording

    out = Path(args.out) if args.out else Path(args.mc_dir) / "campaign.rrd"
    _check_writable(out.parent)
    tmp = out.with_name(f".{out.stem}.partial.rrd")
    try:
        write_campaign_recording(tmp, Path(args.mc_dir), max_trajectories=args.trajectories)
        os.replace(tmp, out)
    finally:
        if tmp.exists():
            tmp.unlink()
    if not args.quiet:
        print(f"wrote {out} ({out.stat().st_size / 1e6:.2f} MB)")
    return 0


def cmd_render(args: argparse.Namespace) -> int:
    from sepmj.sim import engine
    from sepmj.views import render

    if args.width % 2 or args.height % 2 or args.width < 16 or args.height < 16:
        raise SepmjError("--width and --height must be even and >= 16 (H.264 needs even sizes)")
    if args.fps <= 0:
        raise SepmjError("--fps must be > 0")
    out = Path(args.out)
    if out.suffix.lower() not in (".mp4", ".gif"):
        raise SepmjError(f"--out {out}: must end in .mp4 or .gif")
    sc, ov, _k, _stored = _run_inputs(args)
    _check_writable(out.parent if str(out.parent) else Path("."))
    if args.keyframes:
        _check_writable(Path(args.keyframes))
    spec = render.RenderSpec(args.width, args.height, args.fps, args.start, args.end, args.camera)
    eng = engine.Engine(sc, 1, ov, nthread=1)
    res = eng.run(trace=True)
    tr = res.trace.arrays()
    times = render.frame_times(tr["t_s"], spec)
    rr = render.SeparationRenderer(eng.vehicle, tr, spec)
    bar = None
    if not args.quiet:
        from sepmj.uq.campaign import Progress

        bar = Progress(len(times), label="render")
    tmp = out.with_name(f".{out.stem}.partial{out.suffix}")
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
            for name, t in render.event_times(tr, res).items():
                f = kdir / f"{t:07.3f}s_{name.replace(' ', '_')}.png"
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
            f"rendered {n} frames at {spec.fps:g} fps ({n / spec.fps:.2f} s), "
            f"{spec.width}x{spec.height}, {spec.camera} camera, "
            f"MUJOCO_GL={os.environ.get('MUJOCO_GL')}: " + ", ".join(map(str, written))
        )
    return 0


def _scenario_arg(p: argparse.ArgumentParser) -> None:
    """The optional SCENARIO positional, defaulting to the packaged paper case."""
    p.add_argument(
        "scenario",
        nargs="?",
        default=None,
        metavar="SCENARIO",
        help="scenario TOML file (default: the packaged paper case; `sepmj init` writes it out)",
    )


def _set_arg(p: argparse.ArgumentParser) -> None:
    """Repeatable --set SECTION.KEY=VALUE overrides."""
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="SECTION.KEY=VALUE",
        help="override one scenario value, e.g. --set spring.stiffness_n_m=25000 "
        "(VALUE is parsed as TOML; repeatable)",
    )


def _cluster_args(p: argparse.ArgumentParser) -> None:
    """--scheduler ADDR | --workers N, and --connect-timeout: run on a Dask cluster."""
    g = p.add_mutually_exclusive_group()
    g.add_argument(
        "--scheduler",
        metavar="ADDR",
        help="run the chunks on the Dask distributed cluster of this scheduler, e.g. "
        "tcp://127.0.0.1:8786 (workers need sepmj, same version); results are identical "
        "to the in-process engine",
    )
    g.add_argument(
        "--workers",
        type=int,
        metavar="N",
        help="start a local Dask cluster of N single-threaded worker processes on "
        "127.0.0.1 and run on it",
    )
    p.add_argument(
        "--connect-timeout",
        type=float,
        default=DEFAULT_CONNECT_TIMEOUT_S,
        metavar="S",
        help="give up on an unreachable scheduler, or one with no workers, after S seconds "
        f"(default {DEFAULT_CONNECT_TIMEOUT_S:g})",
    )


def _sample_args(p: argparse.ArgumentParser, verb: str) -> None:
    """--from MC_DIR with --sample K or --worst: one Monte Carlo sample alone."""
    p.add_argument(
        "--from",
        dest="from_dir",
        metavar="MC_DIR",
        help=f"{verb} one sample of a Monte Carlo campaign directory",
    )
    p.add_argument("--sample", type=int, metavar="K", help=f"the sample index to {verb} (--from)")
    p.add_argument(
        "--worst",
        action="store_true",
        help=f"{verb} the sample with the smallest clearance after the spring stroke",
    )


def _run_inputs(args: argparse.Namespace):
    """Scenario, per-world overrides, sample index and stored outputs of a run:
    the scenario (with --set), or one campaign sample (--from)."""
    from sepmj.core import scenario

    if args.from_dir:
        if args.scenario or args.set:
            raise SepmjError("--from runs a campaign sample: give no SCENARIO or --set")
        if args.sample is None and not args.worst:
            raise SepmjError("--from needs --sample K or --worst")
        return _replay(args)
    if args.sample is not None or args.worst:
        raise SepmjError("--sample and --worst need --from MC_DIR")
    return scenario.load(args.scenario, args.set), {}, None, None


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="sepmj",
        description="Stage separation analysis on MuJoCo: 15-DOF simulation of a booster, "
        "a payload and its parachute, after Samani & Pourtakdoust.",
    )
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser(
        "simulate",
        help="run one separation and write a Rerun recording, summary and plots",
        description="Simulate one separation. Writes DIR/separation.rrd (Rerun recording), "
        "DIR/summary.json, DIR/relative_distance.png and DIR/inertial_positions.png, and "
        "prints a one-screen summary. Exit code 0 on success, 1 if the simulation "
        "diverged, 2 on bad input.",
    )
    _scenario_arg(p)
    p.add_argument(
        "--out",
        default=DEFAULT_OUT,
        metavar="DIR",
        help=f"output directory, created if needed (default: ./{DEFAULT_OUT})",
    )
    _set_arg(p)
    p.add_argument("--quiet", action="store_true", help="print nothing on success")
    _sample_args(p, "replay")
    p.add_argument(
        "--frames",
        action="store_true",
        help="also render one key frame per event (headless GL, as `sepmj render`) into the "
        "recording, so one file shows both",
    )
    p.set_defaults(func=cmd_simulate)

    def common(p: argparse.ArgumentParser, out_default: str) -> None:
        _scenario_arg(p)
        p.add_argument(
            "--out",
            default=out_default,
            metavar="DIR",
            help=f"output directory (default: ./{out_default})",
        )
        _set_arg(p)
        p.add_argument(
            "--threads",
            type=int,
            default=0,
            metavar="T",
            help="parallelism (default 0: all CPUs): batch threads for fosm, worker "
            "processes for mc; results do not depend on it",
        )
        p.add_argument(
            "--quiet", action="store_true", help="print nothing on success (no progress bar either)"
        )

    p = sub.add_parser(
        "fosm",
        help="first-order Taylor statistics (paper Eq. 7.1) in 2P + 1 runs",
        description="FOSM of the scenario's [[dispersions]]: central differences at +-1 sigma "
        "give the gradient and diagonal curvature; the first-order variance and second-order "
        "mean of Eq. 7.1 and importance factors at every analysis time, and E, E +- 3 sigma of "
        "d_rel on a time grid. Writes DIR/stats.json, envelope.png, importance.png.",
    )
    common(p, "sepmj-fosm")
    p.set_defaults(func=cmd_fosm)

    p = sub.add_parser(
        "mc",
        help="Monte Carlo batch mode over batched MuJoCo rollouts",
        description="Monte Carlo of the scenario's [[dispersions]]. Sample i is seeded by "
        "(seed, i), so results are identical whatever the chunk size or thread count. "
        "Finished chunks are kept in DIR/chunks; Ctrl-C stops at a chunk boundary and "
        "--resume DIR finishes the campaign. Writes DIR/samples.npz (exact), samples.csv, "
        "stats.json and figures.",
    )
    common(p, DEFAULT_MC_OUT)
    p.add_argument(
        "--runs",
        type=int,
        metavar="N",
        help="number of samples (default: the scenario's uncertainty.mc_runs)",
    )
    p.add_argument(
        "--seed",
        type=int,
        metavar="S",
        help="campaign seed (default: the scenario's uncertainty.seed)",
    )
    p.add_argument(
        "--chunk-size",
        type=int,
        metavar="C",
        help="samples per batch (default: the scenario's uncertainty.chunk_size)",
    )
    p.add_argument("--resume", metavar="DIR", help="finish an interrupted campaign in DIR")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    _cluster_args(p)
    p.add_argument(
        "--rrd",
        action="store_true",
        help="also write DIR/campaign.rrd, the campaign's Rerun recording",
    )
    p.set_defaults(func=cmd_mc)

    p = sub.add_parser(
        "sweep",
        help="design trade study: FOSM or Monte Carlo at every point of a design grid",
        description="Run FOSM or Monte Carlo at every point of a grid of scenario values "
        "(the Cartesian product of the --grid keys, first key slowest), in this process or on "
        "a Dask cluster. Writes DIR/sweep.json and sweep.csv (per point: E and E +- 3 sigma "
        "of d_rel at the critical times, P(d_rel < safe distance) and P(recontact), with "
        "Clopper-Pearson 95%% intervals for Monte Carlo), p_unsafe.png, and each point's "
        "results under DIR/points/. --resume DIR finishes an interrupted sweep.",
    )
    _scenario_arg(p)
    p.add_argument(
        "--grid",
        action="append",
        default=[],
        metavar="KEY=V1,V2,...",
        help="one grid axis: a numeric scenario key and its values, e.g. "
        "--grid spring.stiffness_n_m=15000,20000,25000 (repeatable)",
    )
    p.add_argument(
        "--method",
        choices=METHODS,
        default=None,
        help="FOSM (2P + 1 runs per point, the default) or Monte Carlo (a campaign per point)",
    )
    common(p, DEFAULT_SWEEP_OUT)
    p.add_argument(
        "--runs", type=int, metavar="N", help="Monte Carlo samples per point (--method mc)"
    )
    p.add_argument(
        "--seed",
        type=int,
        metavar="S",
        help="Monte Carlo seed, shared by every point (--method mc; default: the scenario's)",
    )
    p.add_argument(
        "--chunk-size",
        type=int,
        metavar="C",
        help="Monte Carlo samples per batch (--method mc; default: the scenario's)",
    )
    p.add_argument(
        "--target",
        type=float,
        metavar="P",
        help="report the grid points whose P(d_rel < safe distance) at every critical time "
        "and P(recontact) are <= P (Monte Carlo: their 95%% upper bounds)",
    )
    p.add_argument("--resume", metavar="DIR", help="finish an interrupted sweep in DIR")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    _cluster_args(p)
    p.set_defaults(func=cmd_sweep)

    p = sub.add_parser(
        "record",
        help="write the Rerun recording of a finished Monte Carlo campaign",
        description="Write a small .rrd of a campaign: E and E +- 3 sigma of d_rel with the "
        "safe line, a reproducible sample of d_rel trajectories, the worst-clearance sample "
        "in 3D, histograms at the critical times and a summary.",
    )
    p.add_argument("mc_dir", metavar="MC_DIR", help="output directory of `sepmj mc`")
    p.add_argument(
        "--out",
        default=None,
        metavar="FILE",
        help="the .rrd to write (default: MC_DIR/campaign.rrd)",
    )
    p.add_argument(
        "--trajectories",
        type=int,
        default=200,
        metavar="N",
        help="at most N d_rel trajectories, chosen reproducibly (default 200)",
    )
    p.add_argument("--quiet", action="store_true", help="print nothing on success")
    p.set_defaults(func=cmd_record)

    p = sub.add_parser(
        "render",
        help="render the separation headless to MP4 or GIF (and PNG key frames)",
        description="Render one separation offline with MuJoCo's Renderer (MUJOCO_GL=egl, "
        "falling back to osmesa; a MUJOCO_GL you set is used alone). A text overlay shows "
        "time, d_rel, clearance and the current event. Exit code 2 if no GL backend works.",
    )
    _scenario_arg(p)
    p.add_argument(
        "--out",
        default="separation.mp4",
        metavar="FILE",
        help="video to write, .mp4 or .gif (default: ./separation.mp4)",
    )
    _set_arg(p)
    p.add_argument("--width", type=int, default=640, help="frame width in pixels (even)")
    p.add_argument("--height", type=int, default=360, help="frame height in pixels (even)")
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
    p.add_argument(
        "--camera",
        choices=("chase", "side"),
        default="chase",
        help="chase: follows the stages and parachute; side: fixed MJCF camera",
    )
    p.add_argument("--keyframes", metavar="DIR", help="also write one PNG per event to DIR")
    _sample_args(p, "render")
    p.add_argument("--quiet", action="store_true", help="no progress bar or summary")
    p.set_defaults(func=cmd_render)

    p = sub.add_parser(
        "compare",
        help="FOSM against Monte Carlo, next to the paper's Tables 3-5",
        description="Write DIR/report.md, comparison.json and envelope_compare.png from a "
        "FOSM and a Monte Carlo directory.",
    )
    p.add_argument("fosm_dir", metavar="FOSM_DIR", help="output directory of `sepmj fosm`")
    p.add_argument("mc_dir", metavar="MC_DIR", help="output directory of `sepmj mc`")
    p.add_argument(
        "--out",
        default="sepmj-compare",
        metavar="DIR",
        help="output directory (default: ./sepmj-compare)",
    )
    p.add_argument("--quiet", action="store_true", help="print nothing on success")
    p.set_defaults(func=cmd_compare)

    p = sub.add_parser(
        "init",
        help="write the packaged paper case as an editable TOML file",
        description="Write the packaged paper-case scenario, with its comments, to PATH.",
    )
    p.add_argument(
        "path",
        nargs="?",
        default="paper.toml",
        metavar="PATH",
        help="file or directory to write (default: ./paper.toml)",
    )
    p.add_argument("--force", action="store_true", help="overwrite an existing file")
    p.set_defaults(func=cmd_init)
    return ap


def _quiet_mujoco() -> None:
    """MuJoCo warnings are counted per world and reported in the results; keep
    them off the console and out of a MUJOCO_LOG.TXT in the working directory."""
    import mujoco

    cfg = mujoco.MjLogConfig.get()
    cfg.logto_console = False
    cfg.logto_file = False
    cfg.set()


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        if args.command == "render" or getattr(args, "frames", False):
            from sepmj.views.render import select_gl_backend

            select_gl_backend()  # before mujoco is imported: it binds GL at import
        elif "mujoco" not in sys.modules:
            # physics needs no OpenGL; a broken MUJOCO_GL must not stop it
            os.environ["MUJOCO_GL"] = "disable"
        _quiet_mujoco()
        return args.func(args)
    except SepmjError as e:
        print(f"sepmj: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("sepmj: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
