"""Subset simulation against plain Monte Carlo on the sepmj model (issue #23, "On our model").

For an EVENT with p ~ 1e-2, runs (or reads) a plain Monte Carlo campaign,
counts the event in its samples (Clopper-Pearson 95% interval), runs
`sepmj reliability --method subset` on the same event, and says whether the
subset estimate lies inside the Monte Carlo interval.

    python tools/bench_subset_mc.py --mc DIR [--runs 20000] [--event 'd_rel@3<8']
        [--runs-per-level 2000] [--seed 1] [--json OUT]

DIR is a `sepmj mc` directory; it is run (`sepmj mc --runs N --seed 7`) if it
does not hold samples.npz yet. Run it with `nice -n 10` on a shared machine.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from scipy import stats as st


def clopper_pearson(k: int, n: int) -> tuple[float, float]:
    lo = float(st.beta.ppf(0.025, k, n - k + 1)) if k > 0 else 0.0
    hi = float(st.beta.ppf(0.975, k + 1, n - k)) if k < n else 1.0
    return lo, hi


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mc", required=True, type=Path, help="a sepmj mc directory")
    ap.add_argument("--runs", type=int, default=20000)
    ap.add_argument("--event", default="d_rel@3<8")
    ap.add_argument("--runs-per-level", type=int, default=2000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--json", type=Path)
    a = ap.parse_args(argv)

    from sepmj.core import scenario
    from sepmj.uq import quantities, uncertainty
    from sepmj.uq.reliability import rare, study

    t0 = time.perf_counter()
    if not (a.mc / "samples.npz").exists():
        subprocess.run(
            [sys.executable, "-m", "sepmj", "mc", "--runs", str(a.runs), "--seed", "7",
             "--out", str(a.mc), "--quiet"], check=True,
        )  # fmt: skip
    mc_s = time.perf_counter() - t0
    table = dict(np.load(a.mc / "samples.npz"))
    sc = scenario.load(a.mc / "scenario.toml")
    params = uncertainty.resolve(sc)
    ev = quantities.parse_event(a.event, sc, [q.path for q in params])
    k_safe = ev.threshold_param
    g = ev.margin(table, table["inputs"][:, k_safe] if k_safe is not None else None)
    n = len(g)
    k = int(np.count_nonzero(g < 0))
    kf = int(np.count_nonzero(np.isnan(g)))
    mc = {"runs": n, "events": k, "failed": kf, "p": k / n, "ci95": clopper_pearson(k, n)}
    t1 = time.perf_counter()
    opts = rare.RareOptions(runs_per_level=a.runs_per_level)
    sub = study.run_reliability(sc, a.event, method="subset", runs=0, seed=a.seed,
                                rare_options=opts)  # fmt: skip
    sub_s = time.perf_counter() - t1
    inside = mc["ci95"][0] <= sub["p"] <= mc["ci95"][1]
    out = {
        "event": a.event,
        "monte_carlo": mc,
        "subset": {k2: sub[k2] for k2 in ("p", "ci95", "cov", "runs", "failed")}
        | {"levels": sub["subset"]["levels"], "wall_s": round(sub_s, 1)},
        "subset_inside_mc_ci95": inside,
        "mc_wall_s": round(mc_s, 1),
    }
    print(
        f"{a.event}: Monte Carlo {k}/{n} = {mc['p']:.4g} [{mc['ci95'][0]:.4g}, "
        f"{mc['ci95'][1]:.4g}]; subset {sub['p']:.4g} [{sub['ci95'][0]:.4g}, "
        f"{sub['ci95'][1]:.4g}] CoV {sub['cov']:.3f} from {sub['runs']} runs "
        f"({sub['subset']['levels']} levels, {sub_s:.0f} s): "
        + ("inside" if inside else "OUTSIDE")
        + " the Monte Carlo interval"
    )
    if a.json:
        a.json.write_text(json.dumps(out, indent=2) + "\n")
    return 0 if inside else 1


if __name__ == "__main__":
    sys.exit(main())
