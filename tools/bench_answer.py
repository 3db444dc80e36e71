"""Runs and wall time each method needs to reach the same answer, side by side.

Two questions of the paper case, each answered by two methods in this run:

1. E and sigma of d_rel at both analysis times, to +-0.5% (means) and +-1%
   (standard deviations), 95% intervals: plain Monte Carlo (`--sampler
   random`) against scrambled Sobol' RQMC (16 replicates). Both stop with
   `--until` on the same targets, so "runs needed" is where the rule stopped:
   looks at 1,024 x 1, 2, 4, ... samples.
2. P(d_rel(+3 s) < safe distance) to +-10% relative (95%): plain Monte
   Carlo with `--until p_unsafe@3=10%` against importance sampling at the
   FORM design point (`sepmj reliability --method is`), whose runs double
   from 250 until its interval is that narrow; its count includes FORM's.

Prints a table (and --json writes it) with the runs, wall time and ratio of
each pair. Usage: python tools/bench_answer.py [--cap 65536] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from sepmj.core import scenario  # noqa: E402
from sepmj.uq import runner, store  # noqa: E402
from sepmj.uq.reliability import study  # noqa: E402

MOMENTS = (
    "mean:d_rel_m@0.6=0.5%",
    "mean:d_rel_m@3=0.5%",
    "std:d_rel_m@0.6=1%",
    "std:d_rel_m@3=1%",
)
P_UNSAFE = "p_unsafe@3=10%"
REPLICATES = 16
MIN_RUNS = 1024


def campaign(tmp: Path, name: str, until, cap: int, sampler: str, threads: int) -> dict:
    out = tmp / name
    kw = {"sampler": sampler, "replicates": REPLICATES if sampler != "random" else None}
    store.prepare(out, None, [], "mc", cap, 2026, 1024, until=until, min_runs=MIN_RUNS, **kw)
    t0 = time.perf_counter()
    runner.run_mc(out, threads=threads, progress=False)
    wall = time.perf_counter() - t0
    stop = json.loads((out / store.STOP).read_text())
    return {
        "method": f"MC ({sampler})" if sampler == "random" else f"RQMC ({sampler}, R={REPLICATES})",
        "runs": stop["runs_used"],
        "wall_s": wall,
        "all_met": stop["all_met"],
        "targets": {t["target"]: t["rel_halfwidth"] for t in stop["targets"]},
    }


def importance(cap: int, threads: int) -> dict:
    sc = scenario.load()
    n = 250
    while True:
        t0 = time.perf_counter()
        r = study.run_reliability(sc, "d_rel@3<safe", method="is", runs=n, seed=7, nthread=threads)
        wall = time.perf_counter() - t0
        rel = (r["ci95"][1] - r["ci95"][0]) / 2 / r["p"]
        if rel <= 0.10 or n >= cap:
            return {
                "method": "IS at the FORM design point",
                "runs": r["runs"],
                "wall_s": wall,
                "all_met": rel <= 0.10,
                "targets": {P_UNSAFE: rel},
                "p": r["p"],
                "ci95": r["ci95"],
            }
        n *= 2


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cap", type=int, default=65536, help="most runs per method")
    ap.add_argument("--threads", type=int, default=0, help="worker processes (0: all CPUs)")
    ap.add_argument("--json", metavar="FILE", help="also write the table as JSON")
    args = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        mc = campaign(tmp, "mc", MOMENTS, args.cap, "random", args.threads)
        qmc = campaign(tmp, "qmc", MOMENTS, args.cap, "sobol", args.threads)
        rows.append(("E, sigma of d_rel to +-0.5% / +-1%", mc, qmc))
        mcp = campaign(tmp, "mcp", (P_UNSAFE,), args.cap, "random", args.threads)
        isr = importance(args.cap, args.threads)
        rows.append(("P(d_rel(+3 s) < safe) to +-10%", mcp, isr))
    print(f"bench_answer: {time.strftime('%Y-%m-%d')}, {platform.machine()}, "
          f"{os.cpu_count()} CPUs, threads={args.threads}")  # fmt: skip
    print(f"{'question':38s} {'method':28s} {'runs':>7s} {'wall s':>8s} {'met':>4s}")
    out = []
    for q, a, b in rows:
        for r in (a, b):
            print(f"{q:38s} {r['method']:28s} {r['runs']:7d} {r['wall_s']:8.1f} "
                  f"{'yes' if r['all_met'] else 'NO':>4s}")  # fmt: skip
        ratio = a["runs"] / b["runs"]
        print(f"{'':38s} {'fewer runs:':28s} {ratio:7.1f}x {a['wall_s'] / b['wall_s']:7.1f}x")
        out.append({"question": q, "baseline": a, "method": b, "runs_ratio": ratio})
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
