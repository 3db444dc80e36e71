"""`sepmj record`: the Rerun recording of a finished Monte Carlo campaign."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from sepmj.cli.common import check_writable
from sepmj.core.errors import SepmjError


def add_parser(sub) -> None:
    p = sub.add_parser(
        "record",
        help="write the Rerun recording of a finished Monte Carlo campaign",
        description="Write a small .rrd of a campaign: the empirical percentile envelope of "
        "d_rel (0.135, 50 and 99.865 percent, each with its 95 percent interval) with the "
        "safe line, a reproducible sample of d_rel trajectories, the min-clearance sample "
        "(the smallest clearance after the spring stroke) in 3D, histograms at the critical "
        "times and a summary. A vehicle campaign: per pair, histograms of d_rel at each "
        "analysis time and of the minimum clearance, the min-clearance sample (the smallest "
        "clearance of any pair, failed samples left out) in 3D, and a summary.",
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
        default=None,
        metavar="N",
        help="at most N d_rel trajectories, chosen reproducibly (default 200; the "
        "booster / payload format's: a vehicle campaign keeps no d_rel curves)",
    )
    p.add_argument("--quiet", action="store_true", help="print nothing on success")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from sepmj.uq import store, vehicle
    from sepmj.views.campaign_record import write_campaign_recording
    from sepmj.views.vcampaign_record import write_vehicle_campaign_recording

    src = Path(args.mc_dir)
    is_vehicle = vehicle.is_vehicle(store.campaign_scenario(src, store.CampaignConfig.load(src)))
    if is_vehicle and args.trajectories is not None:
        from sepmj.cli.matrix import NO_CURVES

        raise SepmjError(f"--trajectories: {src}: {NO_CURVES}")
    out = Path(args.out) if args.out else src / "campaign.rrd"
    check_writable(out.parent)
    tmp = out.with_name(f".{out.stem}.partial.rrd")
    try:
        if is_vehicle:
            write_vehicle_campaign_recording(tmp, src)
        else:
            n = 200 if args.trajectories is None else args.trajectories
            write_campaign_recording(tmp, src, max_trajectories=n)
        os.replace(tmp, out)
    finally:
        if tmp.exists():
            tmp.unlink()
    if not args.quiet:
        print(f"wrote {out} ({out.stat().st_size / 1e6:.2f} MB)")
    return 0
