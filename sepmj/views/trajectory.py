"""`trajectory.csv`: every body's state at every trace time, for pandas or a spreadsheet.

One row per trace time; the first column `t_s` (run time, s), then per body,
in the scenario's order, `BODY.NAME_UNIT`:

* `BODY.x_m`, `BODY.y_m`, `BODY.z_m`: CG position, launch-site frame (x
  downrange, y cross-range, z up), m;
* `BODY.vx_m_s`, `BODY.vy_m_s`, `BODY.vz_m_s`: CG velocity, same frame, m/s;
* 6-DOF bodies only: `BODY.yaw_deg`, `BODY.pitch_deg`, `BODY.roll_deg`: the
  body's attitude as 3-2-1 Euler angles from the launch-site frame (yaw about
  z, then pitch about the new y, positive nose up, then roll about x), deg;
  `BODY.qw`, `BODY.qx`, `BODY.qy`, `BODY.qz`: the body-to-world quaternion;
  `BODY.p_deg_s`, `BODY.q_deg_s`, `BODY.r_deg_s`: body rates in body axes;
* `BODY.mach`, `BODY.q_pa`: Mach number and dynamic pressure (Pa) at its CG.

Then per listed pair `PAIR.d_rel_m` and `PAIR.clearance_m`.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation


def columns(res, world: int = 0) -> dict[str, np.ndarray]:
    """Column name -> (T,) values of one world."""
    tr, w = res.trace, world
    out = {"t_s": tr["t_s"][:, w]}
    for k, b in enumerate(res.scenario.bodies):
        n = b.name
        for i, ax in enumerate("xyz"):
            out[f"{n}.{ax}_m"] = tr["pos_m"][:, w, k, i]
        for i, ax in enumerate("xyz"):
            out[f"{n}.v{ax}_m_s"] = tr["vel_m_s"][:, w, k, i]
        if b.dof == 6:
            q = tr["quat_wxyz"][:, w, k]
            yaw, pitch, roll = np.degrees(
                Rotation.from_quat(q, scalar_first=True).as_euler("ZYX")
            ).T
            out[f"{n}.yaw_deg"], out[f"{n}.pitch_deg"], out[f"{n}.roll_deg"] = yaw, -pitch, roll
            for i, c in enumerate("wxyz"):
                out[f"{n}.q{c}"] = q[:, i]
            for i, c in enumerate("pqr"):
                out[f"{n}.{c}_deg_s"] = np.degrees(tr["rates_rad_s"][:, w, k, i])
        out[f"{n}.mach"] = tr["mach"][:, w, k]
        out[f"{n}.q_pa"] = tr["q_pa"][:, w, k]
    for k, p in enumerate(res.pairs):
        out[f"{p.name}.d_rel_m"] = tr["d_rel_m"][:, w, k]
        out[f"{p.name}.clearance_m"] = tr["clearance_m"][:, w, k]
    return out


def write_csv(res, path: Path, world: int = 0) -> Path:
    """Write world `world`'s trajectory.csv (module docstring) to path."""
    cols = columns(res, world)
    names = list(cols)
    data = np.stack([cols[c] for c in names], axis=1)
    with open(path, "w", newline="") as f:
        wr = csv.writer(f)
        wr.writerow(names)
        for row in data:
            wr.writerow([repr(float(x)) for x in row])
    return path
