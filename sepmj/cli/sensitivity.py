"""`sepmj sensitivity`: first-order and total Sobol' indices beside FOSM importance factors."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from sepmj.cli.common import Staging, check_writable, common_args, load_scenario

DEFAULT_SENSITIVITY_OUT = "sepmj-sensitivity"


def add_parser(sub) -> None:
    p = sub.add_parser(
        "sensitivity",
        help="global sensitivity: Sobol' indices with 95%% CIs beside FOSM importance",
        description="Variance-based global sensitivity of d_rel at every analysis time and "
        "of the minimum clearance after the stroke: first-order and total Sobol' indices "
        "(Saltelli 2010 via scipy.stats.sobol_indices, a scrambled Sobol' design of n (P + 2) "
        "worlds) with bootstrap 95% intervals, beside FOSM's importance factors (2P + 1 more "
        "worlds). Writes DIR/sensitivity.json and sobol.png.",
    )
    common_args(p, DEFAULT_SENSITIVITY_OUT)
    p.add_argument(
        "--runs",
        type=int,
        default=2048,
        metavar="N",
        help="world budget (default 2048); the base size is the largest power of 2 n with "
        "n (P + 2) <= N",
    )
    p.add_argument(
        "--seed", type=int, default=0, metavar="S", help="design and bootstrap seed (default 0)"
    )
    p.add_argument(
        "--output",
        action="append",
        default=[],
        metavar="QUANTITY",
        help="a quantity to analyse, e.g. d_rel@3, clearance@0.6, rel_angle@0.6 or "
        "t_reach@safe (repeatable; default: d_rel at every analysis time and "
        "min_clearance_after_stroke; on a vehicle, a quantity of a pair, e.g. "
        "payload-fairing_left:clearance@1, default each pair's min_clearance; grammar: "
        "docs/explanation/statistics.md, 'Quantities and events')",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from sepmj import api
    from sepmj.views import sensitivityplots

    sc = load_scenario(args)
    out = Path(args.out)
    check_writable(out)
    res = api.sensitivity(
        sc, runs=args.runs, seed=args.seed, threads=args.threads, outputs=tuple(args.output)
    ).data
    with Staging(out) as tmp:
        (tmp / "sensitivity.json").write_text(json.dumps(res, indent=2) + "\n")
        sensitivityplots.sobol_figure(tmp / "sobol.png", res)
    if not args.quiet:
        print_sensitivity(res)
        print(f"  wrote {out}/: sensitivity.json, sobol.png")
    return 0


def print_sensitivity(r: dict) -> None:
    print(
        f"Sobol' indices of {r['scenario']}: {r['runs']} runs (n = {r['n_base']}), "
        f"{r['failed']} failed; {r['message']}"
    )
    for name, o in r["outputs"].items():
        print(f"  {name}")
        print(f"    {'parameter':28s} {'S1':>7s} {'95% CI':>17s} {'ST':>7s} {'FOSM':>7s}")
        for p in r["parameters"]:
            lo, hi = o["first_order_ci95"][p]
            fo = o["fosm_importance"][p] if o["fosm_importance"] else float("nan")
            print(
                f"    {p:28s} {o['first_order'][p]:7.3f} [{lo:6.3f}, {hi:6.3f}] "
                f"{o['total_order'][p]:7.3f} {fo:7.3f}"
            )
