"""`sepmj fosm`: first-order Taylor statistics (paper Eq. 7.1) in 2P + 1 runs."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from sepmj.cli.common import (
    Staging,
    check_writable,
    common_args,
    load_scenario,
    print_stats,
    table_warnings,
)


def add_parser(sub) -> None:
    p = sub.add_parser(
        "fosm",
        help="first-order Taylor statistics (paper Eq. 7.1) in 2P + 1 runs",
        description="FOSM of the scenario's [[dispersions]]: central differences at +-1 sigma "
        "give the gradient and diagonal curvature; the first-order variance and second-order "
        "mean of Eq. 7.1 and importance factors at every analysis time, and E, E +- 3 sigma of "
        "d_rel on a time grid. Writes DIR/stats.json, envelope.png, importance.png.",
    )
    common_args(p, "sepmj-fosm")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from sepmj import api
    from sepmj.views import uqplots

    sc = load_scenario(args)
    out = Path(args.out)
    check_writable(out)
    st = api.fosm(sc, threads=args.threads).stats
    with Staging(out) as tmp:
        (tmp / "stats.json").write_text(json.dumps(st, indent=2) + "\n")
        if st.get("format") != "vehicle":  # the figures draw the paper case's one pair
            uqplots.fosm_figures(tmp, st, sc.analysis.safe_distance_m)
    for line in table_warnings(st):
        print(line, file=sys.stderr)
    if not args.quiet:
        print_stats(st)
        figures = "" if st.get("format") == "vehicle" else ", envelope.png, importance.png"
        print(f"  wrote {out}/: stats.json{figures}")
    return 0
