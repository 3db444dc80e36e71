"""Parachute geometry for drawing: sizes from S*C_D, the canopy mesh, lines.

Pure functions, SI units. The physics models the parachute as a point mass
with a drag area S*C_D; the drawing gives that drag area a shape:

- the nominal diameter D0 = sqrt(4 S0 / pi), with S0 = (S*C_D) / C_D0;
- an inflated canopy of projected diameter K_P * D0, apex at the point mass
  (the riser tendon's `chute_apex` site), mouth towards the payload;
- suspension lines from the skirt to a confluence point L_S * D0 ahead of it,
  and the riser from there to the payload's attachment point.
"""

from __future__ import annotations

import numpy as np

CD0_ASSUMED = 0.5  # nominal-area drag coefficient of a supersonic ribbon drogue (0.4-0.55)
K_P = 0.7  # projected/nominal diameter of an inflated ribbon canopy (~2/3)
CANOPY_DEPTH = 0.45  # dome depth / projected diameter, a flattened hemisphere
L_S = 1.0  # suspension-line length / D0, the usual design ratio
N_LINES = 12  # suspension lines drawn (one per gore edge of the mesh)
BAG_DIAMETER_M = 0.20  # deployment bag, matching the scenario's ~0.02 m2 bag drag area
BAG_LENGTH_M = 0.35


def nominal_diameter_m(cd_s_m2: float) -> float:
    """D0 = sqrt(4 S0 / pi) with S0 = S*C_D / CD0_ASSUMED, m (0 for no drag area)."""
    return float(np.sqrt(4.0 * max(cd_s_m2, 0.0) / (CD0_ASSUMED * np.pi)))


def canopy_mesh(n_gores: int = N_LINES, n_rings: int = 6) -> tuple[np.ndarray, np.ndarray]:
    """A closed thin dome of unit projected diameter, apex at the origin, mouth along +z.

    Returns:
        vertices (V, 3) and triangle faces (F, 3) int; the mouth is at z = CANOPY_DEPTH.
    """
    th = np.linspace(0, np.pi / 2, n_rings + 1)[1:]
    ph = np.linspace(0, 2 * np.pi, n_gores, endpoint=False)
    shells = []
    skin = 0.02  # inner skin inset: a closed volume, which MuJoCo's mesh compiler wants
    for r_mouth, z_apex in ((0.5, 0.0), (0.5 - skin, skin * CANOPY_DEPTH)):
        r = r_mouth * np.sin(th)
        z = z_apex + (CANOPY_DEPTH - z_apex) * (1 - np.cos(th))
        ring = np.stack(
            [np.outer(r, np.cos(ph)), np.outer(r, np.sin(ph)), np.repeat(z[:, None], n_gores, 1)],
            axis=-1,
        ).reshape(-1, 3)
        shells.append(np.vstack([[0.0, 0.0, z_apex], ring]))
    nv = 1 + n_rings * n_gores
    faces = []
    for s, off in ((0, 0), (1, nv)):
        for j in range(n_gores):
            j1 = (j + 1) % n_gores
            a, b = 1 + j, 1 + j1
            faces.append((off, off + a, off + b) if s == 0 else (off, off + b, off + a))
            for i in range(n_rings - 1):
                p, q = 1 + i * n_gores + j, 1 + i * n_gores + j1
                p2, q2 = p + n_gores, q + n_gores
                if s == 0:
                    faces += [(off + p, off + p2, off + q2), (off + p, off + q2, off + q)]
                else:
                    faces += [(off + p, off + q2, off + p2), (off + p, off + q, off + q2)]
    last = 1 + (n_rings - 1) * n_gores
    for j in range(n_gores):  # close the skirt between the skins
        j1 = (j + 1) % n_gores
        o0, o1, i0, i1 = last + j, last + j1, nv + last + j, nv + last + j1
        faces += [(o0, i0, i1), (o0, i1, o1)]
    return np.vstack(shells), np.asarray(faces, dtype=np.int64)


def frame_along(axis: np.ndarray) -> np.ndarray:
    """A rotation matrix (3, 3) whose third column is the unit vector along `axis`."""
    z = axis / np.linalg.norm(axis)
    ref = np.array([0.0, 0.0, 1.0]) if abs(z[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    x = np.cross(ref, z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def rigging(
    apex_m: np.ndarray, attach_m: np.ndarray, cd_s_m2: float
) -> dict[str, np.ndarray | float]:
    """Where the inflated canopy, its lines and the riser are drawn.

    Args:
        apex_m: (3,) the parachute point mass (canopy apex), world frame, m.
        attach_m: (3,) the riser's attachment on the payload, world frame, m.
        cd_s_m2: current drag area S*C_D, m^2.

    Returns:
        d0_m, dp_m: nominal and projected diameters, m; rot (3, 3): canopy frame
        (z from apex towards the payload); skirt (N_LINES, 3) rim points, m;
        confluence (3,), m; centre (3,): middle of the dome, m.
    """
    axis = attach_m - apex_m
    span = float(np.linalg.norm(axis))
    rot = frame_along(axis if span > 1e-9 else np.array([1.0, 0.0, 0.0]))
    d0 = nominal_diameter_m(cd_s_m2)
    dp = K_P * d0
    depth = CANOPY_DEPTH * dp
    ph = np.linspace(0, 2 * np.pi, N_LINES, endpoint=False)
    rim_local = np.stack([0.5 * dp * np.cos(ph), 0.5 * dp * np.sin(ph), np.full(N_LINES, depth)])
    skirt = apex_m + (rot @ rim_local).T
    reach = min(depth + L_S * d0, max(span - 0.05, depth))  # the confluence stays on the riser
    return {
        "d0_m": d0,
        "dp_m": dp,
        "rot": rot,
        "skirt": skirt,
        "confluence": apex_m + rot[:, 2] * reach,
        "centre": apex_m + rot[:, 2] * 0.5 * depth,
    }
