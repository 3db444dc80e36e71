"""The points of a pair's bodies d_rel is measured between (`Pair.d_rel_reference`).

"structure": each body's CG as flown. "with_stowed": a body that carries
parachutes is measured at its CG with them stowed, m_b r_b + sum m_c r_c over
(m_b + sum m_c), r_c each parachute's stowage point: a point fixed in the
carrier, where the stage's CG is until ejection (the paper's d_rel, whose
payload's mass properties are given with the parachute inside). The engine
flies a carrier as its structure, so the point sits off the body's CG by an
offset fixed in its frame, computed here once from the model as built.
"""

from __future__ import annotations

import mujoco
import numpy as np


def offsets(sc, compiled, value, n: int) -> list[tuple[np.ndarray | None, np.ndarray | None]]:
    """Per pair, (a's, b's) reference point from the body's CG in its frame, (N, 3) m;
    None where it is the CG.

    Args:
        sc: the scenario as flown (carriers as their structures).
        compiled: its `build.Compiled`.
        value: path -> (N,) per-world values (`VehicleEngine.value`).
        n: number of worlds.
    """
    m = compiled.model
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)  # as built: every parachute at its stowage point
    out = []
    for p in sc.pairs:
        ends = []
        for body in (p.a, p.b):
            off = None
            chutes = [c for c in sc.parachutes if c.carrier == body]
            if p.d_rel_reference == "with_stowed" and chutes:
                ib = compiled.body[body]
                rot = d.xmat[ib].reshape(3, 3)
                total = np.array(value(f"bodies.{body}.mass_kg"), dtype=float, copy=True)
                moment = np.zeros((n, 3))
                for c in chutes:
                    m_c = value(f"bodies.{c.body}.mass_kg")
                    r = rot.T @ (d.xipos[compiled.body[c.body]] - d.xipos[ib])  # body frame
                    moment += m_c[:, None] * r
                    total = total + m_c
                off = moment / total[:, None]
            ends.append(off)
        out.append((ends[0], ends[1]))
    return out


def d_rel(sc, compiled, xipos: np.ndarray, xmat: np.ndarray, offs: list) -> np.ndarray:
    """(N, P) each pair's distance between its reference points, m.

    Args:
        xipos: (N, nbody, 3) the bodies' CGs; xmat: (N, nbody, 9) their frames.
        offs: `offsets`.
    """
    n = len(xipos)

    def point(i: int, off: np.ndarray | None) -> np.ndarray:
        if off is None:
            return xipos[:, i]
        return xipos[:, i] + np.einsum("nij,nj->ni", xmat[:, i].reshape(n, 3, 3), off)

    if not sc.pairs:
        return np.zeros((n, 0))
    ends = [
        point(compiled.body[p.a], oa) - point(compiled.body[p.b], ob)
        for p, (oa, ob) in zip(sc.pairs, offs, strict=True)
    ]
    return np.linalg.norm(np.stack(ends, 1), axis=2)
