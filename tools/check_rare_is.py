"""Independent check of wake-spring's P(recontact): fixed-proposal importance sampling.

NAIS and subset simulation adapt to the runs they see, and can lock onto part
of a thin failure set. This check does not adapt: it draws n worlds from one
Gaussian in standard normal space, fixed before any run (mean +4 sigma in
(C_A)stage2 and -1 sigma in (C_A)stage1, where the booster comes back; widths
1.3 there and 1.2 for the spring, 1 elsewhere), weighs each by the ratio of
the inputs' density to the proposal's, and reports the unbiased estimate of
P for the scenario's window event (`min_clearance@0.1..3<1e-6`) and for the
engine's recontact flag, on the same worlds, with their 95% intervals.

    python tools/check_rare_is.py [--runs 3000] [--seed 11] [--out FILE.npz]

Measured 2026-12-18 (2-core machine shared with three other agents, ~5 min):
3,000 runs, window 1.36e-4 [9.8e-5, 1.74e-4] (CoV 0.14), flag 1.15e-4
[8.1e-5, 1.49e-4] (CoV 0.15); 23 of 507 window hits are near misses the flag
does not count (the scenario's header says why). Run it with `nice -n 10` on
a shared machine.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
from scipy import stats as st

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from sepmj.core import scenario  # noqa: E402
from sepmj.uq import mc, quantities, uncertainty  # noqa: E402

SCENARIO = "wake-spring"
WINDOW_EVENT = "min_clearance@0.1..3<1e-6"
# Proposal in standard space, by input path: (mean, width); others (0, 1).
PROPOSAL = {
    "aero.booster.ca_scale": (-1.0, 1.3),
    "aero.payload.ca_scale": (4.0, 1.3),
    "spring.stiffness_n_m": (0.0, 1.2),
}
CHUNK = 250  # worlds per engine batch, one progress line each


def estimate(w: np.ndarray, hit: np.ndarray) -> tuple[float, float]:
    """(P, its standard error) of the weighted indicator mean."""
    v = w * hit
    return float(v.mean()), float(v.std(ddof=1) / np.sqrt(len(v)))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3000)
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--out", type=Path, help="write u, log-weights and both margins (npz)")
    a = ap.parse_args(argv)
    sc = scenario.load(SCENARIO)
    params = uncertainty.resolve(sc)
    corr = uncertainty.correlation_matrix(sc)
    paths = [q.path for q in params]
    m = np.array([PROPOSAL.get(p, (0.0, 1.0))[0] for p in paths])
    s = np.array([PROPOSAL.get(p, (0.0, 1.0))[1] for p in paths])
    u = m + s * np.random.default_rng(a.seed).standard_normal((a.runs, len(paths)))
    logw = st.norm.logpdf(u).sum(1) - st.norm.logpdf(u, m, s).sum(1)
    events = {
        "window": quantities.parse_event(WINDOW_EVENT, sc, paths),
        "flag": quantities.parse_event("recontact", sc, paths),
    }
    g = {k: np.full(a.runs, np.nan) for k in events}
    t0 = time.perf_counter()
    for lo in range(0, a.runs, CHUNK):
        hi = min(lo + CHUNK, a.runs)
        res = mc.run_samples(sc, params, uncertainty.normal_to_physical(params, corr, u[lo:hi]))
        for k, ev in events.items():
            g[k][lo:hi] = ev.margin(res, None)
        p, se = estimate(np.exp(logw[:hi]), g["window"][:hi] < 0)
        print(f"{hi} runs, {time.perf_counter() - t0:.0f} s: window P {p:.3g} (se {se:.2g})",
              flush=True)  # fmt: skip
    w = np.exp(logw)
    for k in events:
        hit = g[k] < 0  # a failed world (NaN) counts as safe here
        p, se = estimate(w, hit)
        lo, hi = p - 1.96 * se, p + 1.96 * se
        print(f"{k:6s}: {int(hit.sum())} hits, P = {p:.3g} [{max(lo, 0):.3g}, {hi:.3g}], "
              f"CoV {se / p if p else float('inf'):.2f}")  # fmt: skip
    only = int(np.count_nonzero((g["window"] < 0) & ~(g["flag"] < 0)))
    print(f"window hits the flag does not count: {only}; flag hits the window misses: "
          f"{int(np.count_nonzero((g['flag'] < 0) & ~(g['window'] < 0)))}")  # fmt: skip
    if a.out:
        np.savez(a.out, u=u, logw=logw, g_window=g["window"], g_recontact=g["flag"])
    return 0


if __name__ == "__main__":
    sys.exit(main())
