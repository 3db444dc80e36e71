"""Timestep convergence study of a scenario's d_rel at the critical times.

The timestep is a model option shared by a batch, so each dt is its own run.
Each run is one batch of 2P + 1 worlds: the nominal point, then each of the
scenario's P dispersed parameters at +3 sigma and at -3 sigma, the others
nominal. It prints:

1. the nominal d_rel at every analysis time and dt, the change on each halving
   and the observed order of convergence, log2(|d(2h) - d(h)| / |d(h) - d(h/2)|);
2. for every point, the change that halving the default timestep makes.

The project's rule: the default timestep is converged when halving it moves
d_rel at each analysis time by less than 0.1%, or by less than 2 cm where
d_rel is small, at every point.

Usage: python tools/convergence.py [SCENARIO] [--dts 0.008,0.004,0.002,...]
       [--integrators euler] [--set K=V ...] [--sigmas 3] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from sepmj.core import scenario  # noqa: E402
from sepmj.sim import engine  # noqa: E402
from sepmj.uq import uncertainty  # noqa: E402

CONVERGED_REL = 1e-3  # the project's criterion: halving dt changes d_rel < 0.1% ...
CONVERGED_ABS_M = 0.02  # ... or < 2 cm where d_rel is small


def points(sc: scenario.Scenario, sigmas: float) -> tuple[list[str], dict[str, np.ndarray]]:
    """Names and engine overrides of the nominal point and the +-sigmas corners."""
    params = uncertainty.resolve(sc)
    x = uncertainty.fosm_points(params, h=sigmas)  # (2P + 1, P): x0, then +h, -h each
    names = ["nominal"] + [f"{q.label} {s}{sigmas:g}σ" for q in params for s in "+-"]
    return names, {q.path: x[:, k] for k, q in enumerate(params)}


def run(path: str | None, sets: list[str], dt: float, integ: str, sigmas: float) -> dict:
    """d_rel (npoints, A) of every point at one timestep, with the point names."""
    sc = scenario.load(
        path, [*sets, f"integration.timestep_s={dt}", f'integration.integrator="{integ}"']
    )
    names, ov = points(sc, sigmas)
    r = engine.Engine(sc, len(names), ov, nthread=1).run()
    if r.failed.any():
        bad = [names[i] for i in np.nonzero(r.failed)[0]]
        raise SystemExit(f"dt={dt:g} s: worlds failed: {', '.join(bad)}")
    return {"names": names, "d_rel_m": r.d_rel_m, "line_stretch_s": r.line_stretch_s}


def converged(d_h: np.ndarray, d_half: np.ndarray) -> np.ndarray:
    """(npoints, A) bool: the rule, for d_rel at h and at h/2."""
    ch = np.abs(d_half - d_h)
    return (ch < CONVERGED_REL * np.abs(d_half)) | (ch < CONVERGED_ABS_M)


def study(
    path: str | None,
    sets: list[str],
    dts: list[float] | None,
    integrators: list[str] | None,
    sigmas: float = 3.0,
) -> dict:
    """Run the study; print its tables; return its figures and the verdict."""
    base = scenario.load(path, sets)
    dt0 = base.integration.timestep_s
    dts = dts or [2 * dt0, dt0, dt0 / 2, dt0 / 4, dt0 / 8]
    integrators = integrators or [base.integration.integrator]
    times = base.analysis.times_after_release_s
    out = {"default_timestep_s": dt0, "dts_s": dts, "times_after_release_s": list(times)}
    ok = True
    for integ in integrators:
        runs = [run(path, sets, dt, integ, sigmas) for dt in dts]
        names = runs[0]["names"]
        d = np.stack([r["d_rel_m"] for r in runs])  # (ndt, npoints, A)
        print(f"integrator {integ}: nominal point")
        print("  dt [s]     " + "".join(f"d_rel(+{t:g} s) [m]   change    order  " for t in times))
        for i, dt in enumerate(dts):
            cells = []
            for j in range(len(times)):
                ch = "" if i == 0 else f"{100 * (d[i, 0, j] / d[i - 1, 0, j] - 1):+.4f}%"
                order = ""
                if i >= 2:
                    a, b = abs(d[i - 2, 0, j] - d[i - 1, 0, j]), abs(d[i - 1, 0, j] - d[i, 0, j])
                    order = f"{np.log2(a / b):.2f}" if a > 0 and b > 0 else "exact"
                cells.append(f"{d[i, 0, j]:14.4f}     {ch:>10s} {order:>6s} ")
            print(f"  {dt:<9g}" + "".join(cells))
        # worst change on each halving over every point
        print(f"  worst |change| on halving over all {len(names)} points (nominal, ±{sigmas:g}σ):")
        for i in range(1, len(dts)):
            rel = np.abs(d[i] / d[i - 1] - 1).max(axis=0)
            ab = np.abs(d[i] - d[i - 1]).max(axis=0)
            print(
                f"  {dts[i - 1]:g} -> {dts[i]:g} s: "
                + "  ".join(
                    f"+{t:g} s: {100 * r_:.4f}% ({100 * a_:.2f} cm)"
                    for t, r_, a_ in zip(times, rel, ab, strict=True)
                )
            )
        entry = {"points": names, "d_rel_m": d.tolist()}
        if dt0 in dts and dt0 / 2 in dts:
            i0, i1 = dts.index(dt0), dts.index(dt0 / 2)
            good = converged(d[i0], d[i1])
            print(f"  halving the default {dt0:g} s, by point:")
            print(
                "  "
                + f"{'point':30s}"
                + "".join(f"d_rel(+{t:g} s) [m]  change           " for t in times)
            )
            for p, name in enumerate(names):
                cells = [
                    f"{d[i0, p, j]:12.4f}  {100 * (d[i1, p, j] / d[i0, p, j] - 1):+.4f}% "
                    f"{100 * (d[i1, p, j] - d[i0, p, j]):+6.2f} cm {'ok ' if good[p, j] else 'NO '}"
                    for j in range(len(times))
                ]
                print(f"  {name:30s}" + "".join(cells))
            if integ == base.integration.integrator:
                ok &= bool(good.all())
            entry["default_converged"] = bool(good.all())
        out[integ] = entry
    out["converged"] = ok
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description="timestep convergence of d_rel")
    ap.add_argument("scenario", nargs="?", default=None)
    ap.add_argument("--dts", default=None, help="default: 2, 1, 1/2, 1/4, 1/8 of the default")
    ap.add_argument("--integrators", default=None, help="default: the scenario's")
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--sigmas", type=float, default=3.0, help="corners at +-this many sigma")
    ap.add_argument("--json", help="also write the figures to this JSON file")
    a = ap.parse_args()
    res = study(
        a.scenario,
        a.set,
        [float(x) for x in a.dts.split(",")] if a.dts else None,
        a.integrators.split(",") if a.integrators else None,
        a.sigmas,
    )
    print(
        f"default timestep converged (halving changes d_rel < {CONVERGED_REL:.1%} "
        f"or < {100 * CONVERGED_ABS_M:g} cm at every point): {res['converged']}"
    )
    if a.json:
        Path(a.json).write_text(json.dumps(res, indent=2) + "\n")


if __name__ == "__main__":
    main()
