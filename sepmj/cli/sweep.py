"""`sepmj sweep`: FOSM or Monte Carlo at every point of a design grid."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from sepmj.cli.common import (
    DEFAULT_SWEEP_OUT,
    check_writable,
    cluster_args,
    common_args,
    load_scenario,
    open_cluster,
)
from sepmj.core.errors import SepmjError
from sepmj.uq.sweepmethods import METHODS


def add_parser(sub) -> None:
    p = sub.add_parser(
        "sweep",
        help="design trade study: FOSM or Monte Carlo at every point of a design grid",
        description="Run FOSM or Monte Carlo at every point of a grid of scenario values "
        "(the Cartesian product of the --grid keys, first key slowest), in this process or on "
        "a Dask cluster. Writes DIR/sweep.json and sweep.csv (per point: E and E +- 3 sigma "
        "of d_rel at the critical times, P(d_rel < safe distance) and P(recontact), with "
        "Clopper-Pearson 95%% intervals for Monte Carlo), p_unsafe.png, and each point's "
        "results under DIR/points/. On a vehicle scenario the grid keys are its named paths "
        "(bodies.NAME.FIELD, springs.NAME.FIELD, ...) and the table is per pair: columns "
        "PAIR:OUTPUT, P(unsafe) against each pair's safe distance, P(recontact) per pair and "
        "of any pair. --resume DIR finishes an interrupted sweep.",
    )
    p.add_argument(
        "--grid",
        action="append",
        default=[],
        metavar="KEY=V1,V2,...",
        help="one grid axis: a numeric scenario key and its values, e.g. "
        "--grid spring.stiffness_n_m=15000,20000,25000, on a vehicle "
        "--grid joints.hinge_left.torque_n_m=1200,1500 (repeatable)",
    )
    p.add_argument(
        "--event",
        action="append",
        default=[],
        metavar="EVENT",
        help="also report P(EVENT) at every point, e.g. 'clearance@0.6<0.5' or "
        "'t_reach@safe>0.5', on a vehicle qualified by a pair: "
        "'payload-fairing_left:clearance@2<1', 'any:recontact' (repeatable; grammar: "
        "docs/explanation/statistics.md, "
        "'Quantities and events')",
    )
    p.add_argument(
        "--method",
        choices=METHODS,
        default=None,
        help="FOSM (2P + 1 runs per point, the default) or Monte Carlo (a campaign per point)",
    )
    common_args(p, DEFAULT_SWEEP_OUT)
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
    cluster_args(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from sepmj.uq import sweep, sweeptable
    from sepmj.views import sweepplots, uqplots

    if args.target is not None and not 0 < args.target < 1:
        raise SepmjError("--target must be a probability in (0, 1)")
    if args.resume:
        if args.scenario or args.set or args.grid or args.event or args.out != DEFAULT_SWEEP_OUT:
            raise SepmjError(
                "--resume DIR continues a sweep: give no SCENARIO, --set, --grid, --event or --out"
            )
        if any(v is not None for v in (args.method, args.runs, args.seed, args.chunk_size)):
            raise SepmjError(
                "--resume DIR continues a sweep: give no --method, --runs, --seed or --chunk-size"
            )
        out = Path(args.resume)
        base = sweep.point_scenario(out, sweep.SweepConfig.load(out), 0)
        cfg = None
    else:
        method = args.method or "fosm"
        if method == "fosm" and any(v is not None for v in (args.runs, args.seed, args.chunk_size)):
            raise SepmjError("--runs, --seed and --chunk-size apply to --method mc only")
        base = load_scenario(args)
        axes = sweep.parse_grid(args.grid, base)  # a vehicle's keys by name: bodies.NAME.FIELD
        out = Path(args.out)
        check_writable(out)
        runs = seed = chunk = None
        if method == "mc":
            u = base.uncertainty
            runs = args.runs if args.runs is not None else u.mc_runs
            seed = args.seed if args.seed is not None else u.seed
            chunk = args.chunk_size if args.chunk_size is not None else u.chunk_size
        cfg = sweep.SweepConfig(
            method, axes, tuple(args.set), runs, seed, chunk, events=tuple(args.event)
        )
        sweep.check_new(out, args.scenario, cfg)
    progress = not (args.no_progress or args.quiet)
    from sepmj.uq import vehicle

    is_vehicle = vehicle.is_vehicle(base)
    try:
        # Connect first: an unreachable scheduler must leave nothing behind.
        with open_cluster(args) as client:
            if cfg is not None:
                sweep.prepare(out, args.scenario, cfg)
            stats = sweep.run(
                out,
                client=client,
                threads=args.threads,
                progress=progress,
                # a vehicle's campaigns write stats.json per pair, no paper figures
                on_complete=None if is_vehicle else uqplots.mc_figures,
            )
    except KeyboardInterrupt:
        if not (out / sweep.CONFIG).exists():
            raise
        print(
            f"sepmj: interrupted; finished points and chunks are kept in {out}. "
            f"Resume with: sepmj sweep --resume {out}",
            file=sys.stderr,
        )
        return 130
    result = sweeptable.summarize(out, stats, args.target)
    sweeptable.write_outputs(out, result)
    sweepplots.write_p_unsafe(out / sweep.FIGURE, result)
    if not args.quiet:
        (_print_vehicle_sweep if result.get("format") == "vehicle" else _print_sweep)(result)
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
        for ev, pe in r.get("p_events", {}).items():
            line += f"  P({ev}) = " + ("-" if pe["p"] is None else f"{pe['p']:.3g}")
        if r["meets_target"] is not None:
            line += "  meets target" if r["meets_target"] else ""
        print(line)
    tg = result["target"]
    if tg is not None:
        ok = tg["meeting"]
        print(f"  target P <= {tg['p']:g} ({tg['criterion']}):")
        print(f"  {len(ok)} of {n} points meet it" + (f": {ok}" if ok else ""))


def _p_text(p: dict) -> str:
    return "-" if p is None or p["p"] is None else f"{p['p']:.3g}"


def _print_vehicle_sweep(result: dict) -> None:
    """A vehicle's sweep: per point its grid values, P(recontact of any pair) and
    the --event probabilities, then per pair P(unsafe) at each time and P(recontact)."""
    keys = [a["key"] for a in result["grid"]]
    times = [f"{t:g}" for t in result["analysis_times_s"] or []]
    n = len(result["points"])
    print(f"sweep ({result['method'].upper()}) of vehicle {result['scenario']}: {n} grid points")
    for r in result["points"]:
        where = ", ".join(f"{k}={r['values'][k]:g}" for k in keys)
        if not r["ok"]:
            print(f"  point {r['point']} ({where}): failed: {r['error']}")
            continue
        line = f"  point {r['point']} ({where}): P(recontact of any pair) "
        line += _p_text(r["p_recontact"])
        for ev, pe in r["p_events"].items():
            line += f", P({ev}) {_p_text(pe)}"
        if r["meets_target"]:
            line += ", meets target"
        print(line)
        for pair, e in r["pairs"].items():
            unsafe = " ".join(f"@{t} {_p_text(e['p_unsafe'][t])}" for t in times)
            print(
                f"    {pair}: P({e['safe_measure']} < {e['safe_distance_m']:g} m) {unsafe}; "
                f"P(recontact) {_p_text(e['p_recontact'])}"
            )
    tg = result["target"]
    if tg is not None:
        ok = tg["meeting"]
        print(f"  target P <= {tg['p']:g} ({tg['criterion']}):")
        print(f"  {len(ok)} of {n} points meet it" + (f": {ok}" if ok else ""))
