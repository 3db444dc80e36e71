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

The booster / payload format (the paper case, on the two-stage engine) writes
the same columns for its bodies `booster`, `payload` and `chute` (the parachute,
3-DOF) and its pair `booster-payload`. There `t_s` is the time after clamp
release (the run's time when the clamp releases at t = 0, as in the paper case),
and `payload.x_m` ... and `payload.vx_m_s` ... are the position and velocity of
the payload stage's CG as the paper gives it, with the parachute stowed inside
(the payload frame's origin, the point d_rel is measured to); the stowed
parachute rides at its stowage point. `chute.mach` and `chute.q_pa` are the
free-stream values at the canopy.

On the WGS-84 Earth (`environment.earth = "wgs84"`) the world frame is
Earth-centred inertial (ECI, equal to ECEF at t = 0): `BODY.x_m` ... and
`BODY.vx_m_s` ... are then the CG's ECI position and inertial velocity, and
every body also has, as NASA's NESC check cases give them
(`sepmj.physics.wgs84.nesc_outputs`):

* `BODY.lat_deg`, `BODY.lon_deg`, `BODY.alt_m`: geodetic latitude, longitude and
  height above the ellipsoid of its CG;
* `BODY.v_north_m_s`, `BODY.v_east_m_s`, `BODY.v_down_m_s`: its velocity relative
  to the Earth in local north-east-down;
* 6-DOF bodies: `BODY.yaw_deg`, `BODY.pitch_deg`, `BODY.roll_deg` are then the
  3-2-1 Euler angles relative to local NED (they replace the launch-frame ones),
  and `BODY.p_deg_s`, `BODY.q_deg_s`, `BODY.r_deg_s` are the body rates relative
  to inertial space, in body axes, as NESC gives them (on the flat Earth the same
  columns are relative to the launch-site frame, which turns with the Earth).
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from sepmj.physics import wgs84

# The WGS-84 Earth's extra columns per body (module docstring), after BODY.vz_m_s.
GEODETIC_COLUMNS = (
    "lat_deg", "lon_deg", "alt_m", "v_north_m_s", "v_east_m_s", "v_down_m_s",
)  # fmt: skip


def columns(res, world: int = 0) -> dict[str, np.ndarray]:
    """Column name -> (T,) values of one world of a vehicle run (`VehicleResult`)."""
    bodies = [(b.name, b.dof) for b in res.scenario.bodies]
    pairs = [p.name for p in res.pairs]
    return _columns(res.trace, bodies, pairs, res.scenario.environment.earth == "wgs84", world)


# The two-stage engine's bodies, in its trace's names (`sepmj.sim.outputs`).
PAPER_BODIES = (("booster", 6), ("payload", 6), ("chute", 3))
PAPER_PAIR = "booster-payload"


def paper_columns(res, world: int = 0) -> dict[str, np.ndarray]:
    """Column name -> (T,) values of one world of a booster / payload run
    (`sepmj.sim.results.RunResult` with a trace; module docstring)."""
    a = res.trace.arrays()
    t_n = len(a["t_s"])
    n = a["booster_pos"].shape[1]
    vel = {"booster": a["booster_vel"], "payload": a["payload_origin_vel"], "chute": a["chute_vel"]}
    zeros = np.zeros((t_n, n, 3))
    tr = {
        "t_s": np.broadcast_to(a["t_s"][:, None], (t_n, n)),
        "pos_m": np.stack([a[f"{b}_pos"] for b, _ in PAPER_BODIES], 2),
        "vel_m_s": np.stack([vel[b] for b, _ in PAPER_BODIES], 2),
        "quat_wxyz": np.stack(
            [a["booster_quat"], a["payload_quat"], np.tile([1.0, 0.0, 0.0, 0.0], (t_n, n, 1))], 2
        ),
        "rates_rad_s": np.stack([a["booster_rates"], a["payload_rates"], zeros], 2),
        "mach": np.stack([a[f"mach_{b}"] for b, _ in PAPER_BODIES], 2),
        "q_pa": np.stack([a[f"q_{b}"] for b, _ in PAPER_BODIES], 2),
        "d_rel_m": a["d_rel"][:, :, None],
        "clearance_m": a["clearance"][:, :, None],
    }
    return _columns(tr, list(PAPER_BODIES), [PAPER_PAIR], False, world)


def _columns(tr, bodies, pairs, geodetic: bool, w: int) -> dict[str, np.ndarray]:
    """The columns from trace arrays (T, N, B, ...): bodies [(name, dof)], pair names."""
    t = tr["t_s"][:, w]
    out = {"t_s": t}
    for k, (n, dof) in enumerate(bodies):
        for i, ax in enumerate("xyz"):
            out[f"{n}.{ax}_m"] = tr["pos_m"][:, w, k, i]
        for i, ax in enumerate("xyz"):
            out[f"{n}.v{ax}_m_s"] = tr["vel_m_s"][:, w, k, i]
        if geodetic:
            g = wgs84.nesc_outputs(
                t, tr["pos_m"][:, w, k], tr["vel_m_s"][:, w, k], tr["quat_wxyz"][:, w, k],
                tr["rates_rad_s"][:, w, k],
            )  # fmt: skip
            for c in GEODETIC_COLUMNS:
                out[f"{n}.{c}"] = g[c]
        if dof == 6:
            q = tr["quat_wxyz"][:, w, k]
            if geodetic:
                yaw, pitch, roll = g["yaw_deg"], g["pitch_deg"], g["roll_deg"]
            else:
                yaw, pitch, roll = np.degrees(
                    Rotation.from_quat(q, scalar_first=True).as_euler("ZYX")
                ).T
                pitch = -pitch
            out[f"{n}.yaw_deg"], out[f"{n}.pitch_deg"], out[f"{n}.roll_deg"] = yaw, pitch, roll
            for i, c in enumerate("wxyz"):
                out[f"{n}.q{c}"] = q[:, i]
            for i, c in enumerate("pqr"):
                out[f"{n}.{c}_deg_s"] = np.degrees(tr["rates_rad_s"][:, w, k, i])
        out[f"{n}.mach"] = tr["mach"][:, w, k]
        out[f"{n}.q_pa"] = tr["q_pa"][:, w, k]
    for k, p in enumerate(pairs):
        out[f"{p}.d_rel_m"] = tr["d_rel_m"][:, w, k]
        out[f"{p}.clearance_m"] = tr["clearance_m"][:, w, k]
    return out


def write_csv(res, path: Path, world: int = 0) -> Path:
    """Write world `world`'s trajectory.csv (module docstring) to path: of a
    vehicle run, or of a booster / payload one (a `RunResult`)."""
    cols = paper_columns(res, world) if hasattr(res, "d_rel_grid_m") else columns(res, world)
    names = list(cols)
    data = np.stack([cols[c] for c in names], axis=1)
    with open(path, "w", newline="") as f:
        wr = csv.writer(f)
        wr.writerow(names)
        for row in data:
            wr.writerow([repr(float(x)) for x in row])
    return path
