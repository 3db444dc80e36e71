"""Timestep convergence study of a scenario's d_rel at the critical times.

Runs the scenario at each dt (a model option shared by a batch, so each dt is
its own run) and each integrator. Prints
d_rel at every analysis time and the change on each halving; the default
timestep is converged when halving it changes d_rel by less than 0.1%.

Usage: python tools/convergence.py [SCENARIO] [--dts 0.002,0.001,0.0005,0.00025]
       [--integrators euler,rk4]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from sepmj.core import scenario  # noqa: E402
from sepmj.sim import engine  # noqa: E402

CONVERGED_REL = 1e-3  # the project's criterion: halving dt changes d_rel < 0.1%


def study(path: str | None, dts: list[float], integrators: list[str]) -> bool:
    base = scenario.load(path)
    times = base.analysis.times_after_release_s
    ok = True
    for integ in integrators:
        print(f"integrator {integ}")
        print("  dt [s]     " + "".join(f"d_rel(+{t:g} s) [m]   change     " for t in times))
        prev = None
        for dt in dts:
            sc = scenario.load(
                path, [f"integration.timestep_s={dt}", f'integration.integrator="{integ}"']
            )
            d = engine.simulate(sc, trace=False).d_rel_m[0]
            cells = []
            for j, v in enumerate(d):
                ch = "" if prev is None else f"{100 * (v / prev[j] - 1):+.4f}%"
                cells.append(f"{v:14.4f}     {ch:>10s} ")
            print(f"  {dt:<9g}" + "".join(cells))
            if (
                prev is not None
                and dt * 2 == base.integration.timestep_s * 1.0
                and integ == base.integration.integrator
            ):
                ok &= bool(
                    all(abs(v / p - 1) < CONVERGED_REL for v, p in zip(d, prev, strict=True))
                )
            prev = d
    return ok


def main() -> None:
    ap = argparse.ArgumentParser(description="timestep convergence of d_rel")
    ap.add_argument("scenario", nargs="?", default=None)
    ap.add_argument("--dts", default="0.002,0.001,0.0005,0.00025")
    ap.add_argument("--integrators", default="euler,rk4")
    a = ap.parse_args()
    ok = study(a.scenario, [float(x) for x in a.dts.split(",")], a.integrators.split(","))
    print(f"default timestep converged (halving changes d_rel < {CONVERGED_REL:.1%}): {ok}")


if __name__ == "__main__":
    main()
