"""`sepmj reliability`: P(EVENT) by FORM, SORM or importance sampling at the design point."""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path

from sepmj.cli.common import Staging, check_writable, common_args
from sepmj.core.files import SCENARIO_COPY

DEFAULT_RELIABILITY_OUT = "sepmj-reliability"


def add_parser(sub) -> None:
    p = sub.add_parser(
        "reliability",
        help="probability of a failure event by FORM, SORM or importance sampling",
        description="Rare-event probability of EVENT over the scenario's [[dispersions]], in "
        "standard normal space: FORM (improved HL-RF, one batch of 2P + 1 worlds per "
        "iteration) gives beta, P = Phi(-beta) and the importance factors; SORM adds the "
        "curvatures of one Hessian batch (Breitung, Hohenbichler, Tvedt); IS samples --runs "
        "worlds around FORM's design point (unbiased, 95% CI and CoV; failed worlds counted "
        "as safe and as failures). EVENT: d_rel@T<safe (the safe distance, dispersed if it "
        "is a dispersion), QUANTITY<THRESHOLD or QUANTITY>THRESHOLD of any quantity, recontact. "
        "Writes DIR/reliability.json.",
    )
    common_args(p, DEFAULT_RELIABILITY_OUT)
    p.add_argument(
        "--event",
        required=True,
        metavar="EVENT",
        help="the failure event, e.g. 'd_rel@3<safe', 'clearance@0.6<0.5', "
        "'min_clearance@0.1..3<0.05', 'rel_angle@0.6>5', 't_reach@safe>0.5' or 'recontact' "
        "(grammar: README 'Quantities and events')",
    )
    p.add_argument(
        "--method",
        choices=("form", "sorm", "is"),
        default="is",
        help="form, sorm, or is: FORM then importance sampling (default)",
    )
    p.add_argument(
        "--runs",
        type=int,
        default=2000,
        metavar="N",
        help="importance-sampling worlds (default 2000; FORM's worlds come on top)",
    )
    p.add_argument(
        "--seed", type=int, default=0, metavar="S", help="importance-sampling seed (default 0)"
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from sepmj.core import scenario
    from sepmj.uq.reliability import study

    sc = scenario.load(args.scenario, args.set)
    out = Path(args.out)
    check_writable(out)
    res = study.run_reliability(
        sc, args.event, method=args.method, runs=args.runs, seed=args.seed, nthread=args.threads
    )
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


def print_reliability(r: dict) -> None:
    print(
        f"{r['method'].upper()} of P({r['event']}) on {r['scenario']}: {r['runs']} runs, "
        f"{r['failed']} failed, {r['wall_s']:.1f} s"
    )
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
