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

With --campaign N it instead checks that the default step gives the same
answers as a reference step (--reference-dt, default 0.25 ms) on the first N
Monte Carlo samples of the scenario's seed: E and sigma of d_rel at each
analysis time within 0.1%, and P(d_rel(+t) < safe distance) at the default
step inside the reference's 95% Clopper-Pearson interval.

Usage: python tools/convergence.py [SCENARIO] [--dts 0.008,0.004,0.002,...]
       [--integrators euler] [--set K=V ...] [--sigmas 3] [--json FILE]
       python tools/convergence.py [SCENARIO] --campaign 2000 [--reference-dt 0.00025]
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
from sepmj.uq import stats, uncertainty  # noqa: E402

CONVERGED_REL = 1e-3  # the project's criterion: halving dt changes d_rel < 0.1% ...
CONVERGED_ABS_M = 0.02  # ... or < 2 cm where d_rel is small
SAME_MOMENTS_REL = 1e-3  # same answers: E and sigma of d_rel within 0.1% of the reference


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


def same_answers(
    path: str | None, sets: list[str], n: int, reference_dt_s: float, nthread: int = 0
) -> dict:
    """The first n Monte Carlo samples at the default step and at reference_dt_s.

    Returns, per analysis time: E and sigma of d_rel at each step, their
    relative differences, P(unsafe) at the default step, the reference's with
    its 95% interval, and whether every check holds ("ok").
    """
    sc = scenario.load(path, sets)
    ref_sc = scenario.load(path, [*sets, f"integration.timestep_s={reference_dt_s}"])
    params = uncertainty.resolve(sc)
    x = uncertainty.sample(
        params, uncertainty.correlation_matrix(sc), sc.uncertainty.seed, np.arange(n)
    )
    ov = {q.path: x[:, k] for k, q in enumerate(params)}
    safe = (
        ov["analysis.safe_distance_m"]
        if "analysis.safe_distance_m" in ov
        else np.full(n, sc.analysis.safe_distance_m)
    )
    res = {"n": n, "timestep_s": sc.integration.timestep_s, "reference_dt_s": reference_dt_s}
    runs = {}
    for key, s_ in (("default", sc), ("reference", ref_sc)):
        runs[key] = engine.Engine(s_, n, ov, nthread=nthread).run()
    ok = True
    for j, t in enumerate(sc.analysis.times_after_release_s):
        row = {}
        for key, r in runs.items():
            good = ~r.failed
            d = r.d_rel_m[good, j]
            row[f"mean_{key}_m"] = float(d.mean())
            row[f"std_{key}_m"] = float(d.std(ddof=1))
            row[f"p_unsafe_{key}"] = stats.probability(r.d_rel_m[:, j] < safe, good)
        row["mean_rel_diff"] = row["mean_default_m"] / row["mean_reference_m"] - 1
        row["std_rel_diff"] = row["std_default_m"] / row["std_reference_m"] - 1
        lo, hi = row["p_unsafe_reference"]["ci95"]
        p = row["p_unsafe_default"]["p"]
        row["ok"] = bool(
            abs(row["mean_rel_diff"]) < SAME_MOMENTS_REL
            and abs(row["std_rel_diff"]) < SAME_MOMENTS_REL
            and lo <= p <= hi
            and not runs["default"].failed.any()
        )
        ok &= row["ok"]
        res[f"{t:g}"] = row
    res["ok"] = ok
    return res


def main() -> None:
    ap = argparse.ArgumentParser(description="timestep convergence of d_rel")
    ap.add_argument("scenario", nargs="?", default=None)
    ap.add_argument("--dts", default=None, help="default: 2, 1, 1/2, 1/4, 1/8 of the default")
    ap.add_argument("--integrators", default=None, help="default: the scenario's")
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--sigmas", type=float, default=3.0, help="corners at +-this many sigma")
    ap.add_argument("--json", help="also write the figures to this JSON file")
    ap.add_argument("--campaign", type=int, help="same-answers check on N MC samples")
    ap.add_argument("--reference-dt", type=float, default=0.00025)
    a = ap.parse_args()
    if a.campaign:
        r = same_answers(a.scenario, a.set, a.campaign, a.reference_dt)
        print(f"{r['n']} samples, {r['timestep_s']:g} s against {r['reference_dt_s']:g} s")
        for key, row in r.items():
            if not isinstance(row, dict):
                continue
            pd, pr = row["p_unsafe_default"], row["p_unsafe_reference"]
            print(
                f"  +{key} s: E {row['mean_default_m']:.4f} / {row['mean_reference_m']:.4f} m"
                f" ({100 * row['mean_rel_diff']:+.4f}%), sigma {row['std_default_m']:.4f} /"
                f" {row['std_reference_m']:.4f} m ({100 * row['std_rel_diff']:+.4f}%),"
                f" P(unsafe) {pd['p']:.4f} in [{pr['ci95'][0]:.4f}, {pr['ci95'][1]:.4f}]"
                f" (reference {pr['p']:.4f}): {'ok' if row['ok'] else 'NO'}"
            )
        print(f"same answers: {r['ok']}")
        if a.json:
            Path(a.json).write_text(json.dumps(r, indent=2) + "\n")
        return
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
