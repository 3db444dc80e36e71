"""The render-only model: the vehicle's look, without its physics.

Built through MjSpec from mjcf/render/scene.xml (ground, sun). The stages
are mocap bodies whose visual geoms are copied from the compiled vehicle, so
a scenario that moves a CG draws the geometry where the physics has it, and
the physics model itself is never touched. Extras that change every frame
(canopy, bag, lines, riser, trails, rings) are drawn as scene geoms; each
carries the id of a named placeholder geom here (group 5, hidden), so that
segmentation renders say which extra a pixel belongs to.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sepmj.core.errors import SepmjError
from sepmj.views.video import canopy

STAGE_BODIES = ("booster", "payload")
VISUAL_GROUP = 2  # the vehicle's visual geom class ("stage"); collision is group 3
HIDDEN_GROUP = 5  # placeholders: never drawn, they only name the extras
EXTRAS = (
    "canopy",
    "bag",
    "suspension_lines",
    "riser",
    "trail_booster",
    "trail_payload",
    "trail_chute",
    "rings",
)


def _scene_path():
    from sepmj.core.paths import mjcf_path

    return mjcf_path("render/scene.xml")


@dataclass(frozen=True)
class RenderModel:
    """A compiled render model and what the renderer looks up in it.

    Attributes:
        model: the MjModel (mocap bodies; no joints, no physics).
        mocap: mocap index of each stage body, by name.
        extra: geom id of each extra's placeholder, by name (EXTRAS).
        stage_geoms: geom ids drawn for each stage, by name.
        ground: the ground plane's geom id.
        canopy_mesh: mesh id of the unit canopy; canopy_frame: (pos (3,), rotation
            (3, 3)) taking its compiled vertices back to the frame it was built in.
        riser_length_m: the riser and suspension length of the vehicle, m.
    """

    model: object
    mocap: dict
    extra: dict
    stage_geoms: dict
    ground: int
    canopy_mesh: int
    canopy_frame: tuple
    riser_length_m: float

    def body_of_geom(self) -> np.ndarray:
        """(ngeom,) a label per geom id: 0 none, 1 booster, 2 payload, 3+ extras (EXTRAS order)."""
        lab = np.zeros(self.model.ngeom, dtype=np.int64)
        for i, name in enumerate(STAGE_BODIES):
            lab[list(self.stage_geoms[name])] = i + 1
        for i, name in enumerate(EXTRAS):
            lab[self.extra[name]] = 3 + i
        return lab


def build(vehicle, width: int, height: int) -> RenderModel:
    """The render model of a compiled vehicle, for frames of width x height pixels."""
    import mujoco

    vm = vehicle.model
    try:
        spec = mujoco.MjSpec.from_file(str(_scene_path()))
    except ValueError as e:
        raise SepmjError(f"cannot load the render scene {_scene_path()}: {e}") from None
    spec.visual.global_.offwidth = max(width, 16)
    spec.visual.global_.offheight = max(height, 16)
    for name in STAGE_BODIES:
        b = vehicle.body[name]
        body = spec.worldbody.add_body(name=name, mocap=True)
        for g in range(vm.body_geomadr[b], vm.body_geomadr[b] + vm.body_geomnum[b]):
            if vm.geom_group[g] != VISUAL_GROUP:
                continue
            body.add_geom(
                name=mujoco.mj_id2name(vm, mujoco.mjtObj.mjOBJ_GEOM, g),
                type=mujoco.mjtGeom(int(vm.geom_type[g])),
                size=vm.geom_size[g].copy(),
                pos=vm.geom_pos[g].copy(),
                quat=vm.geom_quat[g].copy(),
                rgba=vm.geom_rgba[g].copy(),
                contype=0,
                conaffinity=0,
                group=VISUAL_GROUP,
            )
    vert, face = canopy.canopy_mesh()
    spec.add_mesh(name="canopy", uservert=vert.ravel(), userface=face.ravel())
    for name in EXTRAS:
        kw = {"type": mujoco.mjtGeom.mjGEOM_SPHERE, "size": [0.01, 0, 0]}
        if name == "canopy":
            kw = {"type": mujoco.mjtGeom.mjGEOM_MESH, "meshname": "canopy"}
        spec.worldbody.add_geom(
            name=name, group=HIDDEN_GROUP, contype=0, conaffinity=0, pos=[0, 0, -1e3], **kw
        )
    try:
        m = spec.compile()
    except ValueError as e:
        raise SepmjError(f"the render scene does not compile: {e}") from None

    def gid(name: str) -> int:
        return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, name)

    stage_geoms = {}
    for name in STAGE_BODIES:
        b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)
        stage_geoms[name] = tuple(range(m.body_geomadr[b], m.body_geomadr[b] + m.body_geomnum[b]))
    riser = vehicle.tendon["riser"]
    mesh = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_MESH, "canopy")
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, m.mesh_quat[mesh])  # built = rot @ compiled + pos
    return RenderModel(
        model=m,
        mocap={
            n: int(m.body_mocapid[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, n)])
            for n in STAGE_BODIES
        },
        extra={n: gid(n) for n in EXTRAS},
        stage_geoms=stage_geoms,
        ground=gid("ground"),
        canopy_mesh=mesh,
        canopy_frame=(m.mesh_pos[mesh].copy(), rot.reshape(3, 3)),
        riser_length_m=float(vm.tendon_lengthspring[riser, 1]),
    )
