"""The views' contract for a vehicle of any number of bodies, and what they share.

A vehicle as the views see it (`vehicle_record`, `vehicle_plots`, `vehicle_video`):

- `model`: a compiled `mujoco.MjModel`. Every vehicle body is a direct child of
  the world and has one freejoint (6-DOF) or three slide joints (a 3-DOF point
  mass). Visual geoms are in groups 0..2, collision geoms in group 3.
- `bodies`: the B body names, in the order of the trace's body axis.
- `pairs`: P entries (pair name, body a, body b).
- `trace`: "t_s" (T,) s after release; "pos_m" (T, B, 3) each body's frame
  origin in the world frame (x downrange, y cross-range, z up), m; "quat_wxyz"
  (T, B, 4) body to world; "d_rel_m" (T, P) CG to CG, m; "clearance_m" (T, P)
  surface to surface, m (may be +inf far apart); optionally "mach" (T, B).
- `events`: (t_s, text) each.

Nothing here imports `mujoco` at module level: the video's worker chooses its GL
backend before MuJoCo is imported.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import mujoco

Pair = tuple[str, str, str]

# Distinct colours (Tableau 10), body i and pair i in turn.
PALETTE: tuple[tuple[int, int, int], ...] = (
    (31, 119, 180),
    (255, 127, 14),
    (44, 160, 44),
    (214, 39, 40),
    (148, 103, 189),
    (140, 86, 75),
    (227, 119, 194),
    (127, 127, 127),
    (188, 189, 34),
    (23, 190, 207),
)
SAFE_RGB = (200, 40, 40)
BIG_M = 1e30  # beyond float32, and far beyond any distance: drawn as missing


def time_words(result: dict) -> str:
    """What the analysis times of a stats, comparison or sweep result count
    from: a vehicle's run clock or each pair's opening (`times_relative_to`),
    the booster / payload format's clamp release."""
    if result.get("format") != "vehicle":
        return "after separation"
    if result.get("times_relative_to") == "open":
        return "after the pair's opening"
    return "from the run's start"


def rgb(i: int) -> tuple[int, int, int]:
    """The i-th colour of PALETTE, cycling."""
    return PALETTE[i % len(PALETTE)]


def finite(a: np.ndarray) -> np.ndarray:
    """a as float64 with infinite and huge (|x| >= BIG_M) entries as NaN: a gap when drawn."""
    a = np.asarray(a, dtype=float)
    return np.where(np.abs(a) < BIG_M, a, np.nan)


def check_trace(bodies: Sequence[str], pairs: Sequence[Pair] | None, trace: dict) -> dict:
    """The trace arrays as float64, checked against the bodies and pairs (pairs
    None: the body arrays only).

    Raises:
        ValueError: a key is missing, a shape disagrees with B bodies and P pairs,
            a name repeats, or a pair names a body not in `bodies`.
    """
    bodies = tuple(bodies)
    if len(set(bodies)) != len(bodies):
        raise ValueError(f"the body names repeat: {bodies}")
    required = ["t_s", "pos_m", "quat_wxyz"]
    if pairs is not None:
        required += ["d_rel_m", "clearance_m"]
    pairs = pairs or ()
    names = [p[0] for p in pairs]
    if len(set(names)) != len(names):
        raise ValueError(f"the pair names repeat: {names}")
    for name, a, b in pairs:
        for body in (a, b):
            if body not in bodies:
                raise ValueError(f"pair {name!r} names body {body!r}, not one of {bodies}")
    out = {}
    for key in required:
        if key not in trace:
            raise ValueError(f"the trace has no {key!r}")
    t = np.asarray(trace["t_s"], dtype=float)
    n_t, n_b, n_p = len(t), len(bodies), len(pairs)
    shapes = {
        "t_s": (n_t,),
        "pos_m": (n_t, n_b, 3),
        "quat_wxyz": (n_t, n_b, 4),
        "d_rel_m": (n_t, n_p),
        "clearance_m": (n_t, n_p),
        "mach": (n_t, n_b),
    }
    for key, shape in shapes.items():
        if key not in trace or (key not in required and key != "mach"):
            continue
        a = np.asarray(trace[key], dtype=float)
        if a.shape != shape:
            raise ValueError(f"trace[{key!r}] has shape {a.shape}, expected {shape}")
        out[key] = a
    if n_t < 1 or np.any(np.diff(t) <= 0):
        raise ValueError("trace['t_s'] must hold at least one time, increasing")
    return out


def body_ids(model: mujoco.MjModel, bodies: Sequence[str]) -> list[int]:
    """The MjModel body id of each name.

    Raises:
        ValueError: a body is not in the model, or is not a child of the world.
    """
    import mujoco

    out = []
    for name in bodies:
        b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
        if b < 0:
            raise ValueError(f"the model has no body {name!r}")
        if int(model.body_parentid[b]) != 0:
            raise ValueError(f"body {name!r} is not a direct child of the world")
        out.append(int(b))
    return out


def body_radius_m(model: mujoco.MjModel, body_id: int) -> float:
    """The radius of a sphere about the body's frame origin that holds all its geoms, m."""
    g = np.flatnonzero(np.asarray(model.geom_bodyid) == body_id)
    if not len(g):
        return 0.0
    pos = np.asarray(model.geom_pos)[g]
    return float((np.linalg.norm(pos, axis=1) + np.asarray(model.geom_rbound)[g]).max())


def place(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    ids: Sequence[int],
    pos_m: np.ndarray,
    quat_wxyz: np.ndarray,
) -> None:
    """Set data.qpos so each body `ids[i]` has frame origin pos_m[i] and attitude
    quat_wxyz[i] (a point mass keeps its own), then run mj_kinematics.

    A freejoint takes the position and quaternion; three slide joints take the
    offset from the body's model position along each slide axis.

    Raises:
        ValueError: a body has neither one freejoint nor three slides.
    """
    import mujoco

    free, slide = int(mujoco.mjtJoint.mjJNT_FREE), int(mujoco.mjtJoint.mjJNT_SLIDE)
    for i, b in enumerate(ids):
        j0, nj = int(model.body_jntadr[b]), int(model.body_jntnum[b])
        types = [int(model.jnt_type[j]) for j in range(j0, j0 + nj)]
        if types == [free]:
            adr = int(model.jnt_qposadr[j0])
            data.qpos[adr : adr + 3] = pos_m[i]
            data.qpos[adr + 3 : adr + 7] = quat_wxyz[i]
        elif types == [slide] * 3:
            rot = np.zeros(9)
            mujoco.mju_quat2Mat(rot, model.body_quat[b])
            offset = np.asarray(pos_m[i], dtype=float) - model.body_pos[b]
            for j in range(j0, j0 + 3):
                axis = rot.reshape(3, 3) @ model.jnt_axis[j]
                data.qpos[model.jnt_qposadr[j]] = offset @ axis
        else:
            name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b)
            raise ValueError(
                f"body {name!r} must have one freejoint or three slide joints, has {nj} joints"
            )
    mujoco.mj_kinematics(model, data)


def from_result(res, world: int = 0) -> tuple:
    """(model, bodies, pairs, trace, events) of a vehicle run's world, as the
    views take them (`sepmj.views.vehicle`)."""
    tr = res.trace
    trace = {
        "t_s": tr["t_s"][:, world],
        # the frame origin, where the geometry is drawn from (a burning body's CG
        # moves off it; the run's "pos_m" is the CG)
        "pos_m": tr["origin_m"][:, world],
        "quat_wxyz": tr["quat_wxyz"][:, world],
        "d_rel_m": tr["d_rel_m"][:, world],
        "clearance_m": tr["clearance_m"][:, world],
        "mach": tr["mach"][:, world],
    }
    pairs = tuple((p.name, p.a, p.b) for p in res.pairs)
    return res.compiled.model, res.body_names, pairs, trace, list(res.events)
