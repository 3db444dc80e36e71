"""The vehicle's MuJoCo geometry as static Rerun archetypes (for `sepmj.views.record`)."""

from __future__ import annotations

import mujoco
import numpy as np
import rerun as rr

from sepmj.sim.model import Vehicle

STAGES = ("booster", "payload")
VISUAL_GROUP_MAX = 2  # geom groups 0..2 are drawn; group 3 holds collision geoms
COLLISION_GROUP = 3


def xyzw(quat_wxyz: np.ndarray) -> np.ndarray:
    """MuJoCo w-first quaternions (..., 4) as Rerun's x, y, z, w order."""
    q = np.asarray(quat_wxyz, dtype=float)
    return np.concatenate([q[..., 1:], q[..., :1]], axis=-1)


def _rgba8(rgba: np.ndarray, alpha: float | None = None) -> np.ndarray:
    """MuJoCo float RGBA (4,) in [0, 1] as uint8, optionally with a new alpha."""
    c = np.clip(np.asarray(rgba, dtype=float), 0.0, 1.0).copy()
    if alpha is not None:
        c[3] = alpha
    return np.rint(c * 255).astype(np.uint8)


def geom_archetype(
    m: mujoco.MjModel, g: int, color: np.ndarray, fill: rr.components.FillMode
) -> rr.AsComponents | None:
    """One MjModel geom as a Rerun primitive in its body's frame, or None if unsupported.

    Cylinders, capsules, spheres, ellipsoids and boxes become Rerun's primitives,
    meshes a Mesh3D (whose faces are always solid); planes, height fields and
    the rest are not drawn.

    Args:
        m: the model.
        g: geom id.
        color: (4,) uint8 RGBA.
        fill: the primitive's fill mode.
    """
    gtype = mujoco.mjtGeom(int(m.geom_type[g]))
    size = np.asarray(m.geom_size[g], dtype=float)
    center = np.asarray(m.geom_pos[g], dtype=float)[None]
    quat = xyzw(m.geom_quat[g])[None]
    if gtype == mujoco.mjtGeom.mjGEOM_CYLINDER:
        # MuJoCo: size = (radius, half-length), axis along geom z, as Rerun's cylinders.
        return rr.Cylinders3D(
            lengths=[2.0 * size[1]],
            radii=[size[0]],
            centers=center,
            quaternions=quat,
            colors=[color],
            fill_mode=fill,
        )
    if gtype == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
        return rr.Ellipsoids3D(
            half_sizes=[size[:3]],
            centers=center,
            quaternions=quat,
            colors=[color],
            fill_mode=fill,
        )
    if gtype == mujoco.mjtGeom.mjGEOM_SPHERE:
        return rr.Ellipsoids3D(
            half_sizes=[np.full(3, size[0])],
            centers=center,
            quaternions=quat,
            colors=[color],
            fill_mode=fill,
        )
    if gtype == mujoco.mjtGeom.mjGEOM_BOX:
        return rr.Boxes3D(
            half_sizes=[size[:3]],
            centers=center,
            quaternions=quat,
            colors=[color],
            fill_mode=fill,
        )
    if gtype == mujoco.mjtGeom.mjGEOM_CAPSULE:
        # MuJoCo: (radius, half-length) about the centre; Rerun: from the origin along +z.
        rot = _rotation(m.geom_quat[g])
        return rr.Capsules3D(
            lengths=[2.0 * size[1]],
            radii=[size[0]],
            translations=center - (rot @ [0.0, 0.0, size[1]])[None],
            quaternions=quat,
            colors=[color],
            fill_mode=fill,
        )
    if gtype == mujoco.mjtGeom.mjGEOM_MESH and m.geom_dataid[g] >= 0:
        k = int(m.geom_dataid[g])
        v0, nv = int(m.mesh_vertadr[k]), int(m.mesh_vertnum[k])
        f0, nf = int(m.mesh_faceadr[k]), int(m.mesh_facenum[k])
        vert = np.asarray(m.mesh_vert[v0 : v0 + nv], dtype=float)
        # the compiled vertices are in the mesh frame, which the geom's pose places
        vert = vert @ _rotation(m.geom_quat[g]).T + center
        return rr.Mesh3D(
            vertex_positions=vert,
            triangle_indices=np.asarray(m.mesh_face[f0 : f0 + nf], dtype=np.uint32),
            albedo_factor=color,
        )
    return None


def _rotation(quat_wxyz: np.ndarray) -> np.ndarray:
    """The (3, 3) rotation matrix of a w-first unit quaternion."""
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, np.asarray(quat_wxyz, dtype=float))
    return rot.reshape(3, 3)


def _same_shape(m: mujoco.MjModel, a: int, b: int) -> bool:
    """Whether geoms a and b have the same type, size and local pose."""
    return bool(
        m.geom_type[a] == m.geom_type[b]
        and np.allclose(m.geom_size[a], m.geom_size[b])
        and np.allclose(m.geom_pos[a], m.geom_pos[b])
        and np.allclose(m.geom_quat[a], m.geom_quat[b])
    )


def body_geoms(m: mujoco.MjModel, body_id: int) -> list[tuple[int, str, np.ndarray, object]]:
    """What `log_body_geometry` draws of one body: (geom id, "geom" or "collision",
    uint8 RGBA, fill mode) each.

    Visual geoms (groups 0..2) are "geom", solid; so are collision geoms (group 3)
    that no visual geom duplicates (e.g. fins), opaque. Every collision geom is
    also "collision", as a wireframe.
    """
    solid, wire = rr.components.FillMode.Solid, rr.components.FillMode.DenseWireframe
    geoms = [g for g in range(m.ngeom) if m.geom_bodyid[g] == body_id]
    visual = [g for g in geoms if m.geom_group[g] <= VISUAL_GROUP_MAX]
    collision = [g for g in geoms if m.geom_group[g] == COLLISION_GROUP]
    drawn = [(g, "geom", _rgba8(m.geom_rgba[g]), solid) for g in visual]
    drawn += [
        (g, "geom", _rgba8(m.geom_rgba[g], alpha=1.0), solid)
        for g in collision
        if not any(_same_shape(m, g, v) for v in visual)
    ]
    drawn += [(g, "collision", _rgba8(m.geom_rgba[g]), wire) for g in collision]
    return drawn


def log_body_geometry(
    rec: rr.RecordingStream, m: mujoco.MjModel, body_id: int, entity: str
) -> list[str]:
    """Log one body's geoms, static, in the body's frame under `entity`.

    Visual geoms (and collision-only ones) go to `<entity>/geom/<name>`, every
    collision geom to `<entity>/collision/<name>` (see `body_geoms`); geom types
    Rerun has no primitive for are skipped.

    Returns:
        The entity paths logged.
    """
    paths = []
    for g, kind, color, fill in body_geoms(m, body_id):
        arch = geom_archetype(m, g, color, fill)
        if arch is None:
            continue
        name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or f"geom_{g}"
        path = f"{entity}/{kind}/{rr.escape_entity_path_part(name)}"
        rec.log(path, arch, static=True)
        paths.append(path)
    return paths


def log_geometry(rec: rr.RecordingStream, vehicle: Vehicle) -> list[str]:
    """Log each stage's geoms, static, in the stage's frame.

    Visual geoms (groups 0..2) go to `world/<stage>/geom/<name>`, solid; so do
    collision geoms (group 3) that no visual geom duplicates (e.g. fins), opaque.
    Every collision geom also goes to `world/<stage>/collision/<name>` as a
    wireframe, which `default_blueprint` hides.

    Returns:
        The entity paths logged.
    """
    paths = []
    for stage in STAGES:
        paths += log_body_geometry(rec, vehicle.model, vehicle.body[stage], f"world/{stage}")
    return paths
