"""Tune the paper case's unknowns so the nominal run lands on the paper's figures.

The paper gives neither its aerodynamic tables nor the separation altitude, the
flight path, or the residual thrust, and says SepPak was "tuned". We fit only
those unknowns, by bounded least squares (scipy.optimize.least_squares):

    unknown                                  target
    separation.altitude_m          \\
    payload C_A level at M 1.5       } --  payload axial force 14,250 N at separation
    booster C_A level at M 1.5        \\    (Mach 1.5 holds by construction)
    thrust.level_n, tail-off time      } -- d_rel 32.64 m at +0.6 s, 63.4 m at +3 s
    separation.flight_path_angle_deg  /     relative position (26.2, 2.5, 19.3) m at +0.6 s
    separation.heading_deg           /

Bounds keep every value physically plausible (see BOUNDS). Each Jacobian is one
batch of P + 1 worlds through the same engine as every other run. The result is
written into sepmj/scenarios/paper.toml (comments kept, by tomlkit), C_A levels
as rescaled tables.

Usage: python tools/tune_paper.py [--dry-run]
"""

from __future__ import annotations

import argparse
import datetime as _dt
import sys
from pathlib import Path

import numpy as np
import tomlkit
from scipy.optimize import least_squares

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from sepmj.core import scenario  # noqa: E402
from sepmj.sim import engine  # noqa: E402

PAPER_TOML = ROOT / "sepmj" / "scenarios" / "paper.toml"

# (path, lower, upper, why the bounds)
BOUNDS = (
    ("separation.altitude_m", 0.0, 12000.0, "a sounding-rocket burnout altitude"),
    ("aero.payload.ca_scale", 0.5, 2.0, "C_A 0.6-2.5 for a blunt dome at M 1.5"),
    ("aero.booster.ca_scale", 0.5, 1.7, "C_A 0.8-2.7: flat face, fins and base"),
    ("thrust.level_n", 0.0, 5000.0, "of the order of the 2 kN spring force it offsets (§3)"),
    ("thrust.tail_off_time_constant_s", 0.3, 30.0, "slow burn-out of motor slivers"),
    ("separation.flight_path_angle_deg", 10.0, 70.0, "a climbing trajectory"),
    ("separation.heading_deg", -20.0, 20.0, "near the launch azimuth"),
    ("parachute.reefed_fill_time_s", 0.05, 0.4, "supersonic drogue fill, 4-20 D/V"),
    ("parachute.mortar_speed_m_s", 15.0, 50.0, "mortar ejection speeds in Knacke ch. 4"),
)
TARGETS = dict(axial_n=14250.0, d06=32.64, d3=63.4, rel=(26.2, 2.5, 19.3))


def outputs(base: scenario.Scenario, x: np.ndarray) -> np.ndarray:
    """Residuals of each parameter row of x, (K, P) -> (K, 6), one batch."""
    x = np.atleast_2d(x)
    ov = {p: x[:, i] for i, (p, *_rest) in enumerate(BOUNDS)}
    r = engine.Engine(base, len(x), ov, nthread=1).run()
    d = TARGETS
    res = np.stack(
        [
            (r.payload_axial_n_at_sep - d["axial_n"]) / d["axial_n"],
            (r.d_rel_m[:, 0] - d["d06"]) / d["d06"],
            (r.d_rel_m[:, 1] - d["d3"]) / d["d3"],
            (r.rel_pos_m[:, 0, 0] - d["rel"][0]) / d["d06"],
            (r.rel_pos_m[:, 0, 1] - d["rel"][1]) / d["d06"],
            (r.rel_pos_m[:, 0, 2] - d["rel"][2]) / d["d06"],
        ],
        axis=1,
    )
    return res


def fit(base: scenario.Scenario) -> tuple[np.ndarray, np.ndarray]:
    x0 = np.array([scenario.get_path(base, p) for p, *_r in BOUNDS], dtype=float)
    lo = np.array([b[1] for b in BOUNDS])
    hi = np.array([b[2] for b in BOUNDS])
    h = np.maximum(np.abs(x0), 1.0) * 1e-3
    cache: dict[bytes, np.ndarray] = {}

    def both(x):
        key = x.tobytes()
        if key not in cache:
            pts = np.vstack([x, x + np.diag(h)])
            res = outputs(base, pts)
            cache[key] = (res[0], ((res[1:] - res[0]) / h[:, None]).T)
        return cache[key]

    sol = least_squares(
        lambda x: both(x)[0],
        x0,
        jac=lambda x: both(x)[1],
        bounds=(lo, hi),
        x_scale=np.maximum(np.abs(x0), 1.0),
        xtol=1e-10,
        ftol=1e-10,
        max_nfev=60,
    )
    return sol.x, sol.fun


def write(x: np.ndarray, res: np.ndarray) -> None:
    doc = tomlkit.parse(PAPER_TOML.read_text())
    today = _dt.date.today().isoformat()
    for (path, *_r), v in zip(BOUNDS, x, strict=True):
        parts = path.split(".")
        if parts[-1] == "ca_scale":
            tab = doc[parts[0]][parts[1]]
            scaled = tomlkit.array()
            scaled.multiline(True)
            for row in tab["ca"]:
                scaled.append([round(float(c) * v, 5) for c in row])
            tab["ca"] = scaled
            tab["ca_scale"] = 1.0  # the level now lives in the table; 1.0 is nominal
            tab["ca_scale"].comment(
                f"dispersion handle for (C_A)stage{1 if parts[1] == 'booster' else 2}"
            )
            continue
        node = doc
        for s in parts[:-1]:
            node = node[s]
        item = node[parts[-1]]
        comment = item.trivia.comment
        node[parts[-1]] = round(float(v), 4)
        if comment:
            node[parts[-1]].comment(comment.lstrip("# "))
    doc["description"] = (
        "Samani & Pourtakdoust two-stage supersonic parachute test projectile"
        f" (tuned {today} by tools/tune_paper.py)"
    )
    PAPER_TOML.write_text(tomlkit.dumps(doc))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dry-run", action="store_true", help="fit and report, write nothing")
    args = ap.parse_args()
    base = scenario.load(PAPER_TOML)
    x, res = fit(base)
    for (p, lo, hi, why), v in zip(BOUNDS, x, strict=True):
        flag = " (at bound)" if np.isclose(v, lo) or np.isclose(v, hi) else ""
        print(f"{p:36s} = {v:10.4f}   [{lo}, {hi}] {why}{flag}")
    names = ("axial", "d(0.6)", "d(3)", "x(0.6)", "y(0.6)", "z(0.6)")
    print(
        "residuals (relative):", ", ".join(f"{n} {r:+.4f}" for n, r in zip(names, res, strict=True))
    )
    if not args.dry_run:
        write(x, res)
        print(f"wrote {PAPER_TOML}")


if __name__ == "__main__":
    main()
