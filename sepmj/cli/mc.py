"""`sepmj mc`: Monte Carlo campaigns, in process or on a Dask cluster, resumable."""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
from pathlib import Path

from sepmj.api.defaults import DEFAULT_REPLICATES
from sepmj.cli.common import (
    DEFAULT_MC_OUT,
    check_live,
    check_writable,
    cluster_args,
    common_args,
    load_scenario,
    open_cluster,
    print_stats,
    table_warnings,
)
from sepmj.core.errors import SepmjError


def add_parser(sub) -> None:
    p = sub.add_parser(
        "mc",
        help="Monte Carlo batch mode over batched MuJoCo rollouts",
        description="Monte Carlo of the scenario's [[dispersions]]. Sample i is seeded by "
        "(seed, i), so results are identical whatever the chunk size or thread count. "
        "Finished chunks are kept in DIR/chunks; Ctrl-C stops at a chunk boundary and "
        "--resume DIR finishes the campaign. Writes DIR/samples.npz (exact), samples.csv, "
        "stats.json and figures.",
    )
    common_args(p, DEFAULT_MC_OUT)
    p.add_argument(
        "--runs",
        type=int,
        metavar="N",
        help="number of samples, or with --until the most to run (default: the scenario's "
        "uncertainty.mc_runs)",
    )
    p.add_argument(
        "--until",
        action="append",
        default=[],
        metavar="TARGET",
        help="stop as soon as this relative 95%% CI half-width is reached (repeatable: all of "
        "them): mean:QUANTITY=REL, std:QUANTITY=REL, p:EVENT=REL, p_unsafe@T=REL or "
        "p_recontact=REL, e.g. mean:d_rel@3=1%%, std:clearance@0.6=5%%, "
        "p:t_reach@safe>0.4=10%% (on a vehicle, qualified by a pair: "
        "mean:payload-fairing_left:min_clearance=1%%; grammar: docs/explanation/statistics.md, "
        "'Quantities and events'), REL "
        "e.g. 1%% or 0.01. Looked at after --min-runs samples, then at each doubling, and at "
        "--runs; the same seed stops at the same count whatever the workers or chunking",
    )
    p.add_argument(
        "--sampler",
        choices=("random", "sobol", "lhs"),
        default="random",
        help="how inputs are drawn: random (independent, sample i from Philox(seed, i); the "
        "default), sobol (scrambled Sobol' points) or lhs (Latin hypercube); sobol and lhs "
        "are randomized QMC, whose intervals come from --replicates independent scramblings",
    )
    p.add_argument(
        "--replicates",
        type=int,
        metavar="R",
        help="independent replicates of a sobol or lhs design (default 16; --runs must be a "
        "multiple, ideally R x a power of two for sobol)",
    )
    p.add_argument(
        "--min-runs",
        type=int,
        metavar="N",
        help="with --until: the first look, and the fewest runs a stop may use (default 1000)",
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
    cluster_args(p)
    p.add_argument(
        "--rrd",
        action="store_true",
        help="also write DIR/campaign.rrd, the campaign's Rerun recording (implied by the "
        "live viewer options below)",
    )
    from sepmj.views.liveargs import add_live_args  # rerun itself loads when run

    add_live_args(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from sepmj.api.studies import run_campaign

    check_live(args)
    from sepmj.sim.tablerange import TablesOutsideGrid
    from sepmj.uq import runner, store, vehicle
    from sepmj.views import uqplots

    if args.resume:
        if args.scenario or args.set or args.out != DEFAULT_MC_OUT:
            raise SepmjError(
                "--resume DIR continues a campaign: give no SCENARIO, --set, --strict-tables or "
                "--out (a campaign keeps the overrides it began with)"
            )
        if args.until or args.min_runs is not None or args.sampler != "random" or args.replicates:
            raise SepmjError(
                "--resume DIR continues a campaign: it keeps its --until, --sampler, --replicates"
            )
        if args.runs is not None or args.seed is not None or args.chunk_size is not None:
            raise SepmjError(
                "--resume DIR continues a campaign: it keeps its --runs, --seed and --chunk-size"
            )
        out = Path(args.resume)
        cfg = store.CampaignConfig.load(out)
        is_vehicle = vehicle.is_vehicle(store.campaign_scenario(out, cfg))
    else:
        base = load_scenario(args)
        is_vehicle = vehicle.is_vehicle(base)
        u = base.uncertainty
        out = Path(args.out)
        check_writable(out)
        runs = args.runs if args.runs is not None else u.mc_runs
        seed = args.seed if args.seed is not None else u.seed
        chunk = args.chunk_size if args.chunk_size is not None else u.chunk_size
        replicates = args.replicates
        if args.sampler != "random" and replicates is None:
            replicates = DEFAULT_REPLICATES
        store.check_new(
            out, base, runs, chunk, tuple(args.until), args.min_runs, args.sampler, replicates
        )
    progress = not (args.no_progress or args.quiet)
    from sepmj.views import live

    live.serve_bind(args, warn=False)  # a bad --serve-bind stops before the campaign
    existed = out.exists()
    try:
        # Connect first: an unreachable scheduler must leave nothing behind.
        figures = None if is_vehicle else uqplots.mc_figures
        with open_cluster(args) as client:
            if args.resume:
                complete = runner.run_mc(
                    out, threads=args.threads, progress=progress, client=client,
                    on_complete=figures,
                )  # fmt: skip
                if not complete:  # every chunk was handed out: a defect, said plainly
                    raise SepmjError(
                        f"campaign {out} ended incomplete; resume it: sepmj mc --resume {out}"
                    )
            else:  # a new campaign: what sepmj.monte_carlo() runs
                run_campaign(
                    base,
                    out,
                    runs=runs,
                    seed=seed,
                    chunk_size=chunk,
                    sampler=args.sampler,
                    replicates=replicates,
                    until=tuple(args.until),
                    min_runs=args.min_runs,
                    threads=args.threads,
                    progress=progress,
                    client=client,
                    on_complete=figures,
                )
    except TablesOutsideGrid:
        if not args.resume:  # strict tables: the new campaign is an error, not a result
            _remove_campaign(out, existed)
        raise
    except KeyboardInterrupt:
        if not (out / store.CONFIG).exists():
            raise
        print(
            f"sepmj: interrupted; finished chunks are kept in {out}. "
            f"Resume with: sepmj mc --resume {out}",
            file=sys.stderr,
        )
        return 130
    rrd = bool(args.rrd or live.wanted(args))
    if rrd:
        from sepmj.views.campaign_record import write_campaign_recording
        from sepmj.views.vcampaign_record import write_vehicle_campaign_recording

        sinks = live.live_sinks(args)
        write = write_vehicle_campaign_recording if is_vehicle else write_campaign_recording
        write(out / "campaign.rrd", out, sinks=sinks)
    st = json.loads((out / "stats.json").read_text())
    for line in table_warnings(st):
        print(line, file=sys.stderr)
    # --stdout carries the recording: the text goes to stderr
    text_to = sys.stderr if getattr(args, "stdout", False) else sys.stdout
    if not args.quiet:
        with contextlib.redirect_stdout(text_to):
            print_stats(st)
        figures = (
            ""
            if is_vehicle
            else ", convergence.png, histograms.png, payload_drag_pdf.png, envelope.png"
        )
        print(
            f"  wrote {out}/: samples.npz, samples.csv, stats.json{figures}"
            + (", campaign.rrd (Rerun recording: rerun campaign.rrd)" if rrd else ""),
            file=text_to,
        )
    if rrd:
        live.finish(args, out / "campaign.rrd", sinks)
    return 0


def _remove_campaign(out: Path, existed: bool) -> None:
    """Remove what `store.prepare` and the chunks wrote to a new campaign
    directory out (and out itself, if this run created it)."""
    import shutil

    from sepmj.core.files import SCENARIO_COPY
    from sepmj.uq import store

    shutil.rmtree(out / store.CHUNKS, ignore_errors=True)
    for name in (store.CONFIG, SCENARIO_COPY, store.STOP):
        (out / name).unlink(missing_ok=True)
    if not existed:
        try:
            out.rmdir()
        except OSError:
            pass
