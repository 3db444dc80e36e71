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
3. P(recontact) of the packaged rare-recontact case `wake-spring` (P ~ 1e-4)
   to a CoV of 0.3: NAIS (or subset simulation, `--rare-method`, which
   needs its 2,000 runs per level on this thin failure set) on its
   recontact window event, as `sepmj reliability --method nais` runs it,
   run here, its runs and CoV measured; plain Monte Carlo against it needs
   n = (1 - p) / (p 0.3^2) runs for that CoV, computed from the p measured
   (at p ~ 1e-4 that is ~1e5 runs, longer than this bench should take), and
   its wall time is that n at the seconds per run of a plain Monte Carlo
   campaign of `--rare-mc-runs` worlds of the same scenario, run here.

Prints a table (and --json writes it) with the runs, wall time and ratio of
each pair. Usage: python tools/bench_answer.py [--cap 65536] [--json FILE]
[--only moments,p_unsafe,rare] [--rare-method nais|subset] [--rare-seed S]
[--rare-runs-per-level N] [--rare-mc-runs N]
"""

from __future__ import annotations

import argparse
import json
import math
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
from sepmj.uq.reliability import rare, study  # noqa: E402

MOMENTS = (
    "mean:d_rel_m@0.6=0.5%",
    "mean:d_rel_m@3=0.5%",
    "std:d_rel_m@0.6=1%",
    "std:d_rel_m@3=1%",
)
P_UNSAFE = "p_unsafe@3=10%"
REPLICATES = 16
MIN_RUNS = 1024
RARE_SCENARIO = "wake-spring"
RARE_EVENT = "min_clearance@0.1..3<1e-6"  # its recontact (the scenario's header says why)
RARE_COV = 0.3
QUESTIONS = ("moments", "p_unsafe", "rare")


def campaign(tmp: Path, name: str, until, cap: int, sampler: str, threads: int,
             scenario_name: str | None = None) -> dict:  # fmt: skip
    out = tmp / name
    kw = {"sampler": sampler, "replicates": REPLICATES if sampler != "random" else None}
    if until:
        kw |= {"until": until, "min_runs": MIN_RUNS}
    store.prepare(out, scenario_name, [], "mc", cap, 2026, 1024, **kw)
    t0 = time.perf_counter()
    runner.run_mc(out, threads=threads, progress=False)
    wall = time.perf_counter() - t0
    if not until:
        return {"runs": cap, "wall_s": wall}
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


def rare_event(method: str, seed: int, n: int | None, mc_runs: int, tmp: Path,
               threads: int) -> tuple:  # fmt: skip
    """Question 3: the rare-event method run (n runs per level, None: the method's
    default, as the command's), and plain Monte Carlo's runs for the same CoV
    from the p it measured, at the seconds per run measured here."""
    sc = scenario.load(RARE_SCENARIO)
    opts = rare.RareOptions(runs_per_level=n)
    t0 = time.perf_counter()
    r = study.run_reliability(sc, RARE_EVENT, method=method, runs=0, seed=seed,
                              nthread=threads, rare_options=opts)  # fmt: skip
    wall = time.perf_counter() - t0
    p = r["p"]
    m = {
        "method": f"{method} ({r[method]['levels']} x {r[method]['runs_per_level']})",
        "runs": r["runs"],
        "wall_s": wall,
        "all_met": r["cov"] <= RARE_COV,
        "targets": {f"cov(P({RARE_EVENT}))": r["cov"]},
        "p": p,
        "ci95": r["ci95"],
        "cov": r["cov"],
        "seed": seed,
    }
    short = campaign(tmp, "mcrare", (), mc_runs, "random", threads, RARE_SCENARIO)
    need = math.ceil((1.0 - p) / (p * RARE_COV**2))
    b = {
        "method": "MC, n = (1-p)/(0.09 p)",
        "runs": need,
        "wall_s": need * short["wall_s"] / short["runs"],
        "all_met": True,
        "targets": {},
        "computed_from": {
            "p": p,
            "s_per_run": short["wall_s"] / short["runs"],
            "timed_runs": short["runs"],
        },  # fmt: skip
    }
    return b, m


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cap", type=int, default=65536, help="most runs per method")
    ap.add_argument("--threads", type=int, default=0, help="worker processes (0: all CPUs)")
    ap.add_argument("--json", metavar="FILE", help="also write the table as JSON")
    ap.add_argument(
        "--only",
        default=",".join(QUESTIONS),
        help=f"questions to run, comma-separated from {','.join(QUESTIONS)}",
    )
    ap.add_argument("--rare-method", choices=rare.METHODS, default="nais")
    ap.add_argument("--rare-seed", type=int, default=1, help="OpenTURNS seed of question 3")
    ap.add_argument(
        "--rare-runs-per-level",
        type=int,
        default=None,
        help="question 3's runs per level (default: the method's, 1,000 for NAIS)",
    )
    ap.add_argument(
        "--rare-mc-runs",
        type=int,
        default=2048,
        help="plain Monte Carlo runs timed for question 3's seconds per run",
    )
    args = ap.parse_args()  # fmt: skip
    only = set(args.only.split(","))
    if not only <= set(QUESTIONS):
        ap.error(f"--only takes {', '.join(QUESTIONS)}, got {args.only!r}")
    rows = []
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        if "moments" in only:
            mc = campaign(tmp, "mc", MOMENTS, args.cap, "random", args.threads)
            qmc = campaign(tmp, "qmc", MOMENTS, args.cap, "sobol", args.threads)
            rows.append(("E, sigma of d_rel to +-0.5% / +-1%", mc, qmc))
        if "p_unsafe" in only:
            mcp = campaign(tmp, "mcp", (P_UNSAFE,), args.cap, "random", args.threads)
            isr = importance(args.cap, args.threads)
            rows.append(("P(d_rel(+3 s) < safe) to +-10%", mcp, isr))
        if "rare" in only:
            b, m = rare_event(args.rare_method, args.rare_seed, args.rare_runs_per_level,
                              args.rare_mc_runs, tmp, args.threads)  # fmt: skip
            rows.append((f"P(recontact), {RARE_SCENARIO}, CoV {RARE_COV}", b, m))
    print(f"bench_answer: {time.strftime('%Y-%m-%d')}, {platform.machine()}, "
          f"{os.cpu_count()} CPUs, threads={args.threads}")  # fmt: skip
    print(f"{'question':38s} {'method':28s} {'runs':>7s} {'wall s':>8s} {'met':>4s}")
    out = []
    for q, a, b in rows:
        for r in (a, b):
            print(f"{q:38s} {r['method']:28s} {r['runs']:7d} {r['wall_s']:8.1f} "
                  f"{'yes' if r['all_met'] else 'NO':>4s}")  # fmt: skip
            if "p" in r and "cov" in r:
                print(f"{'':38s} p = {r['p']:.3g} [{r['ci95'][0]:.3g}, {r['ci95'][1]:.3g}], "
                      f"CoV {r['cov']:.3f}, seed {r['seed']}")  # fmt: skip
        ratio = a["runs"] / b["runs"]
        print(f"{'':38s} {'fewer runs:':28s} {ratio:7.1f}x {a['wall_s'] / b['wall_s']:7.1f}x")
        out.append({"question": q, "baseline": a, "method": b, "runs_ratio": ratio})
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
