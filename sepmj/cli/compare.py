"""`sepmj compare`: FOSM against Monte Carlo, next to the scenario's reference values."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from sepmj.cli.common import (
    Staging,
    check_writable,
)


def add_parser(sub) -> None:
    p = sub.add_parser(
        "compare",
        help="FOSM against Monte Carlo, with the dispersed inputs, next to the scenario's "
        "[reference] values if it declares them (the paper case: the paper's Tables 3-5)",
        description="Write DIR/report.md, comparison.json and envelope_compare.png from a "
        "FOSM and a Monte Carlo directory. Reference rows appear only for a scenario that "
        "declares a [reference] section. A vehicle scenario's campaigns are compared pair by "
        "pair, under the pairs' names, with one envelope panel per pair.",
    )
    p.add_argument("fosm_dir", metavar="FOSM_DIR", help="output directory of `sepmj fosm`")
    p.add_argument("mc_dir", metavar="MC_DIR", help="output directory of `sepmj mc`")
    p.add_argument(
        "--reliability",
        action="append",
        default=[],
        metavar="DIR",
        help="also report a `sepmj reliability` directory's probability (repeatable)",
    )
    p.add_argument(
        "--out",
        default="sepmj-compare",
        metavar="DIR",
        help="output directory (default: ./sepmj-compare)",
    )
    p.add_argument("--quiet", action="store_true", help="print nothing on success")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from sepmj.views import report, uqplots

    fosm, mc = report.load_stats(Path(args.fosm_dir)), report.load_stats(Path(args.mc_dir))
    c = report.compare(fosm, mc)
    rel = [report.load_reliability(Path(d)) for d in args.reliability]
    c["reliability"] = rel
    out = Path(args.out)
    check_writable(out)
    with Staging(out) as tmp:
        if c.get("format") == "vehicle":  # a panel per pair, its safe measure
            uqplots.pair_envelopes(tmp / "envelope_compare.png", c)
        else:
            _paper_envelope(tmp, fosm, mc)
        (tmp / "comparison.json").write_text(json.dumps(c, indent=2) + "\n")
        (tmp / "report.md").write_text(report.markdown(c, fosm, mc, ["envelope_compare.png"], rel))
    if not args.quiet:
        print((out / "report.md").read_text())
    return 0


def _paper_envelope(tmp: Path, fosm: dict, mc: dict) -> None:
    from sepmj.views import uqplots

    uqplots.envelope(
        tmp / "envelope_compare.png",
        mc["grid"],
        fosm["safe_distance_m"]["mean"],
        "E and E ± 3σ of d_rel: Monte Carlo (band) and FOSM",
        other=fosm["grid"],
        other_label="FOSM",
    )
