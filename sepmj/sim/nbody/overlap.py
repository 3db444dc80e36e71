"""Bodies that overlap at the start: refused before a vehicle flies.

Two bodies whose collision geometry interpenetrates at the start would be
blown apart by MuJoCo's contact solver in the first steps, a push that is no
mechanism of the file's. `check_start_overlap` measures, on the compiled
model at qpos0 (the stack as placed: the separation state turns and moves it
rigidly, `sepmj.sim.nbody.start`, so no distance changes), the signed distance
(`mujoco.mj_geomDistance`) between every two geoms of different bodies that
MuJoCo would collide (contype / conaffinity, no exclusion): deeper than
START_OVERLAP_TOL_M is an error naming both bodies and the depth. Bodies that
touch, or sit at a stated gap (a clamp's seat), pass; geoms MuJoCo would not
collide (a stowed canopy's, collision = false) are not checked.
"""

from __future__ import annotations

import mujoco

from sepmj.core.scenario import error_at

# Interpenetration accepted at the start, m: 1 mm. Faces meant to touch are
# placed to the file's digits (the packaged vehicles' closest faces sit 2 mm
# apart); the convex solver reads two touching cylinder faces at 4e-16 m and
# 0.5 mm of overlap at -5.0e-4 m (measured), so the tolerance only forgives
# rounding in a file's placements, and a stack overlapping by a millimetre or
# more is a placement mistake whose contact push dwarfs any mechanism's.
START_OVERLAP_TOL_M = 1.0e-3
# Distances beyond this are not refined (only interpenetration matters), m.
_DISTMAX_M = 0.01
# The convex solver's iterations for the check: at MuJoCo's default (35) its
# penetration depth of two cylinders overlapping by 0.5 m reads 0.4915 m; at
# 1000, 0.49999 m (measured, MuJoCo 4.1). The run keeps the model's own.
CHECK_CCD_ITERATIONS = 1000


def _collides(m: mujoco.MjModel, g1: int, g2: int) -> bool:
    """Whether MuJoCo would test the two geoms for contact (contype/conaffinity)."""
    t1, a1 = int(m.geom_contype[g1]), int(m.geom_conaffinity[g1])
    t2, a2 = int(m.geom_contype[g2]), int(m.geom_conaffinity[g2])
    return bool((t1 & a2) or (t2 & a1))


def _excluded(m: mujoco.MjModel) -> set[frozenset[int]]:
    """Body id pairs a <contact><exclude> names (body1 << 16 + body2; none are
    generated today)."""
    return {frozenset((int(s) >> 16, int(s) & 0xFFFF)) for s in m.exclude_signature}


def start_overlaps(sc, compiled) -> list[tuple[str, str, float]]:
    """(body a, body b, depth m > 0) of every two bodies whose colliding geoms
    interpenetrate at the start, deepest first, body order within each."""
    m = compiled.model
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    iterations = m.opt.ccd_iterations
    m.opt.ccd_iterations = max(iterations, CHECK_CCD_ITERATIONS)
    try:
        return _overlaps(sc, compiled, m, d)
    finally:
        m.opt.ccd_iterations = iterations


def _overlaps(sc, compiled, m, d) -> list[tuple[str, str, float]]:
    excluded = _excluded(m)
    name_of = {i: b for b, i in compiled.body.items()}
    geoms = [g for g in range(m.ngeom) if int(m.geom_bodyid[g]) in name_of]
    worst: dict[tuple[str, str], float] = {}
    order = {b: k for k, b in enumerate(sc.body_names)}
    for i, g1 in enumerate(geoms):
        b1 = int(m.geom_bodyid[g1])
        for g2 in geoms[i + 1 :]:
            b2 = int(m.geom_bodyid[g2])
            if b1 == b2 or frozenset((b1, b2)) in excluded or not _collides(m, g1, g2):
                continue
            dist = mujoco.mj_geomDistance(m, d, g1, g2, _DISTMAX_M, None)
            if dist < -START_OVERLAP_TOL_M:
                a, b = sorted((name_of[b1], name_of[b2]), key=order.__getitem__)
                worst[(a, b)] = max(worst.get((a, b), 0.0), -float(dist))
    return sorted(((a, b, x) for (a, b), x in worst.items()), key=lambda e: -e[2])


def check_start_overlap(sc, compiled) -> None:
    """ScenarioError (naming the file, or the --set that placed the body) for
    two bodies interpenetrating by more than START_OVERLAP_TOL_M at the start."""
    found = start_overlaps(sc, compiled)
    if not found:
        return
    a, b, depth = found[0]
    more = f" (and {len(found) - 1} more pair(s))" if len(found) > 1 else ""
    # the key: the placement a --set moved, if one did, else the later body's
    set_keys = [o.partition("=")[0].strip() for o in sc.origin.overrides]
    moved = [k for x in (b, a) for k in set_keys if k.startswith(f"bodies.{x}.placement")]
    raise error_at(
        sc.origin,
        (moved or [f"bodies.{b}.placement"])[0],
        f"bodies '{a}' and '{b}' overlap at the start: their collision geometry "
        f"interpenetrates by {depth:.4g} m (more than {START_OVERLAP_TOL_M:g} m){more}. "
        "The contact solver would push them apart; place them touching or at a gap",
    )


__all__ = ["START_OVERLAP_TOL_M", "check_start_overlap", "start_overlaps"]
