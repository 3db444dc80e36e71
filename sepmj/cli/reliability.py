"""`sepmj reliability`: P(EVENT) by FORM, SORM, importance sampling at the design point,
or, with no design point, subset simulation or NAIS through OpenTURNS."""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path

from sepmj.api.defaults import DEFAULT_IS_RUNS, RARE
from sepmj.cli.common import (
    Staging,
    check_writable,
    cluster_args,
    common_args,
    load_scenario,
    open_cluster,
)
from sepmj.core.errors import SepmjError
from sepmj.core.files import SCENARIO_COPY

DEFAULT_RELIABILITY_OUT = "sepmj-reliability"


def add_parser(sub) -> None:
    p = sub.add_parser(
        "reliability",
        help="probability of a failure event by FORM, SORM, importance sampling, subset "
        "simulation or NAIS",
        description="Rare-event probability of EVENT over the scenario's [[dispersions]], in "
        "standard normal space: FORM (improved HL-RF, one batch of 2P + 1 worlds per "
        "iteration) gives beta, P = Phi(-beta) and the importance factors; SORM adds the "
        "curvatures of one Hessian batch (Breitung, Hohenbichler, Tvedt); IS samples --runs "
        "worlds around FORM's design point (unbiased, 95% CI and CoV; failed worlds counted "
        "as safe and as failures). subset (subset simulation) and nais (non-parametric "
        "adaptive importance sampling) need no design point, so they hold for non-smooth "
        "events such as minima over time: they run on OpenTURNS through sepmj's bridge, "
        "--runs-per-level worlds per level, and report P, its 95% CI and CoV (failed worlds "
        "steer them as failures; P with them safe is reported too). EVENT: d_rel@T<safe "
        "(the safe distance, dispersed if it is a dispersion), QUANTITY<THRESHOLD or "
        "QUANTITY>THRESHOLD of any quantity, recontact. "
        "Writes DIR/reliability.json.",
    )
    common_args(p, DEFAULT_RELIABILITY_OUT)
    p.add_argument(
        "--event",
        required=True,
        metavar="EVENT",
        help="the failure event, e.g. 'd_rel@3<safe', 'clearance@0.6<0.5', "
        "'min_clearance@0.1..3<0.05', 'rel_angle@0.6>5', 't_reach@safe>0.5' or 'recontact' "
        "(grammar: docs/explanation/statistics.md, 'Quantities and events'); on a vehicle, "
        "an event of a pair: "
        "'payload-fairing_left:clearance@1<2.5', 'payload-fairing_left:recontact' or "
        "'any:recontact'",
    )
    p.add_argument(
        "--method",
        choices=("form", "sorm", "is", *RARE),
        default="is",
        help="form, sorm, is: FORM then importance sampling (default), subset: subset "
        "simulation, nais: non-parametric adaptive importance sampling",
    )
    p.add_argument(
        "--runs",
        type=int,
        default=None,
        metavar="N",
        help=f"importance-sampling worlds (--method is only; default {DEFAULT_IS_RUNS}; "
        "FORM's worlds come on top)",
    )
    p.add_argument(
        "--level-probability",
        type=float,
        default=None,
        metavar="P0",
        help="subset and nais: the fraction of a level's runs below its threshold, in "
        "(0, 0.5] (subset's conditional probability, NAIS's quantile level; default 0.1)",
    )
    p.add_argument(
        "--runs-per-level",
        type=int,
        default=None,
        metavar="N",
        help="subset and nais: worlds per level or iteration (default 2000 for subset, "
        "1000 for nais; at least 10 / P0, so that 10 runs fall below each threshold)",
    )
    p.add_argument(
        "--seed",
        type=int,
        default=None,
        metavar="S",
        help="importance-sampling seed, or the OpenTURNS seed of subset and nais (default 0; "
        "--method form and sorm draw nothing)",
    )
    cluster_args(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from sepmj import api
    from sepmj.core import scenario

    check_options(args)
    sc = load_scenario(args)
    out = Path(args.out)
    check_writable(out)
    with open_cluster(args) as client:
        res = api.reliability(
            sc,
            args.event,
            method=args.method,
            runs=args.runs,
            seed=0 if args.seed is None else args.seed,
            level_probability=args.level_probability,
            runs_per_level=args.runs_per_level,
            threads=args.threads,
            client=client,
        ).data
    # the scenario copy lets `sepmj simulate --from DIR --design-point` replay it
    src, ov = scenario.copy_inputs(args.scenario, sc, args.set)
    res["overrides"] = list(ov)
    with Staging(out) as tmp:
        shutil.copyfile(src, tmp / SCENARIO_COPY)
        (tmp / "reliability.json").write_text(json.dumps(res, indent=2) + "\n")
    if not args.quiet:
        print_reliability(res)
        print(f"  wrote {out}/: reliability.json, scenario.toml")
        if res.get("design_point"):
            print(f"  replay the design point: sepmj simulate --from {out} --design-point")
    return 0


def check_options(args: argparse.Namespace):
    """The subset/NAIS options (a `rare.RareOptions`), or None for FORM, SORM and IS;
    SepmjError for an option the method does not use, or values that estimate
    nothing (`sepmj.api.risk.rare_options`)."""
    from sepmj.api.risk import rare_options

    if args.method in ("form", "sorm"):  # FORM's batches draw nothing
        given = [f for f, v in (("--runs", args.runs), ("--seed", args.seed)) if v is not None]
        if given:
            raise SepmjError(
                f"{' and '.join(given)}: --method {args.method} samples nothing (its batches "
                "are fixed by the design-point search); they set the importance sampling of "
                "--method is, and --seed the levels of subset and nais"
            )
    return rare_options(
        args.method,
        runs=args.runs,
        level_probability=args.level_probability,
        runs_per_level=args.runs_per_level,
        seed=0 if args.seed is None else args.seed,
        distributed=bool(args.scheduler or args.workers),
    )


def print_reliability(r: dict) -> None:
    print(
        f"{r['method'].upper()} of P({r['event']}) on {r['scenario']}: {r['runs']} runs, "
        f"{r['failed']} failed, {r['wall_s']:.1f} s"
    )
    if r["method"] in RARE:
        print_rare(r)
        return
    print(f"  beta = {r['beta']:.4f}, FORM P = Phi(-beta) = {r['form']['p']:.4g}")
    if "sorm" in r:
        s = r["sorm"]
        fmt = lambda v: "undefined" if v is None else f"{v:.4g}"  # noqa: E731
        print(
            f"  SORM P: Breitung {fmt(s['p_breitung'])}, Hohenbichler "
            f"{fmt(s['p_hohenbichler'])}, Tvedt {fmt(s['p_tvedt'])}"
        )
    if r["ci95"] is not None:
        f = r["is"]["failed_counted_as_failure"]
        print(
            f"  IS P = {r['p']:.4g} [{r['ci95'][0]:.4g}, {r['ci95'][1]:.4g}], CoV {r['cov']:.3f}; "
            f"failed counted as failure: {f['p']:.4g} [{f['ci95'][0]:.4g}, {f['ci95'][1]:.4g}]"
        )
    print("  design point: " + ", ".join(f"{k} = {v:.5g}" for k, v in r["design_point"].items()))
    print("  alpha^2:      " + ", ".join(f"{k} {v:.3f}" for k, v in r["importance"].items()))
    for w in r["warnings"]:
        print(f"  warning: {w}")


def print_rare(r: dict) -> None:
    """The subset or NAIS lines of `print_reliability`."""
    d = r[r["method"]]
    what = "levels" if r["method"] == "subset" else "iterations"
    ci = r["ci95"]
    cov = "inf" if r["cov"] is None else f"{r['cov']:.3f}"
    print(f"  P = {r['p']:.4g} [{ci[0]:.4g}, {ci[1]:.4g}] (95%), CoV {cov}")
    print(
        f"  {d['levels']} {what} of {d['runs_per_level']} runs, level probability "
        f"{d['level_probability']:g}; thresholds " + ", ".join(f"{t:.4g}" for t in d["thresholds"])
    )
    if r["failed"]:
        s = d["failed_counted_as_safe"]
        print(f"  failed worlds counted as failures; counted as safe: P = {s['p']}")
    for w in r["warnings"]:
        print(f"  warning: {w}")
