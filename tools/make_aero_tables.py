"""Generate the paper case's aerodynamic tables (ours: the paper gives none).

The paper's coefficients come from Missile DATCOM, which it does not print. We
build plausible axisymmetric tables from textbook models instead:

* axial force: C_A(M, a) = C_A0 * f(M) * g(a), with f a supersonic drag-rise shape
  normalised to 1 at M = 1.5, and g(a) = cos(a)|cos(a)| (axial force reverses when
  the flow comes from the rear; base flow is weaker, hence the 0.6 factor);
* normal force after Jorgensen (NASA TR R-474, 1977): potential term
  C_Na/2 * sin(2a) * cos(a/2) plus viscous crossflow eta*C_dc*(A_p/A_ref)*sin(a)^2;
* moment about the stage's forward end: C_m = -C_N * x_cp / D, with the centre
  of pressure moving from x_cp0 at small incidence to the planform centroid x_p.

Run `python tools/make_aero_tables.py` to print the TOML for both stages; the
tuner (tools/tune_paper.py) calls `tables()` to rescale C_A0.
"""

from __future__ import annotations

import math

MACH = (0.2, 0.6, 0.8, 0.9, 1.0, 1.1, 1.2, 1.5, 2.0, 2.5, 3.0)
# Drag-rise shape of a blunt body, normalised at M = 1.5 (Hoerner, Fluid-Dynamic Drag, ch. 16-18).
DRAG_RISE = (0.62, 0.66, 0.72, 0.82, 0.98, 1.05, 1.06, 1.0, 0.92, 0.86, 0.82)
ALPHA_DEG = (0.0, 2.0, 5.0, 10.0, 15.0, 20.0, 30.0, 45.0, 60.0, 90.0, 120.0, 150.0, 180.0)

# Per stage: C_A0 at M=1.5, normal-force slope per rad, crossflow eta*C_dc*A_p/A_ref,
# small-incidence and crossflow centres of pressure (m aft of the forward end),
# diameter, damping derivatives C_mq and C_lp per rad.
STAGES = {
    "booster": dict(ca0=1.60, cna=6.0, xflow=5.1, xcp0=1.55, xp=1.10, d=0.35, cmq=-60.0, clp=-5.0),
    "payload": dict(ca0=1.25, cna=2.0, xflow=11.5, xcp0=2.00, xp=2.25, d=0.35, cmq=-20.0, clp=-0.5),
}


def _r(x: float) -> float:
    return round(x, 5) + 0.0


def tables(stage: str, ca0: float | None = None) -> dict:
    """Tables of one stage as TOML-ready lists; ca0 overrides C_A at M = 1.5."""
    s = dict(STAGES[stage])
    if ca0 is not None:
        s["ca0"] = ca0
    ca, cn, cm = [], [], []
    for f in DRAG_RISE:
        ra, rn, rm = [], [], []
        for a_deg in ALPHA_DEG:
            a = math.radians(a_deg)
            c = math.cos(a)
            g = c * abs(c) * (1.0 if c >= 0 else 0.6)
            ra.append(_r(s["ca0"] * f * g))
            pot = 0.5 * s["cna"] * math.sin(2 * a) * math.cos(a / 2)
            visc = s["xflow"] * math.sin(a) ** 2
            n = pot + visc
            xcp = (pot * s["xcp0"] + visc * s["xp"]) / n if n != 0 else s["xcp0"]
            rn.append(_r(n))
            rm.append(_r(-n * xcp / s["d"]))
        ca.append(ra)
        cn.append(rn)
        cm.append(rm)
    nm = len(MACH)
    return dict(
        mach=list(MACH),
        alpha_deg=list(ALPHA_DEG),
        ca=ca,
        cn=cn,
        cm=cm,
        cmq=[s["cmq"]] * nm,
        clp=[s["clp"]] * nm,
        cl0=[0.0] * nm,
    )


def main() -> None:
    for stage in STAGES:
        t = tables(stage)
        print(f"[aero.{stage}]")
        for k, v in t.items():
            if isinstance(v[0], list):
                print(f"{k} = [")
                for row in v:
                    print("  [" + ", ".join(f"{x:.5g}" for x in row) + "],")
                print("]")
            else:
                print(f"{k} = [" + ", ".join(f"{x:.5g}" for x in v) + "]")
        print()


if __name__ == "__main__":
    main()
