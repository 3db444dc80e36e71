"""Scene geoms drawn each frame: the parachute, lines and riser, trails, rings.

Each function appends to an MjvScene after `update_scene`, tags what it adds
with the placeholder geom of its extra (scene.EXTRAS), so segmentation
renders attribute the pixels, and returns nothing.
"""

from __future__ import annotations

import numpy as np

from sepmj.views.video import canopy

CANOPY_RGBA = (1.0, 0.42, 0.08, 1.0)  # international orange
BAG_RGBA = (0.55, 0.5, 0.3, 1.0)
LINE_RGBA = (0.97, 0.97, 0.9, 1.0)
RISER_RGBA = (1.0, 0.9, 0.25, 1.0)
TRAIL_RGBA = {
    "booster": (0.95, 0.5, 0.15),
    "payload": (0.2, 0.45, 0.95),
    "chute": (1.0, 0.85, 0.1),
}
SAFE_RING_RGBA = (0.9, 0.1, 0.1, 1.0)
RING_RGBA = (0.92, 0.92, 0.92, 1.0)  # opaque: no depth sorting
TRAIL_S = 1.0  # trail length, s of flight behind each CG
TRAIL_STEP_S = 0.04  # trail vertex spacing
RING_SEGMENTS = 48


class SceneWriter:
    """Appends tagged geoms to one MjvScene.

    Args:
        scene: the MjvScene (after update_scene).
        extra: placeholder geom id of each extra, by name.
    """

    def __init__(self, scene, extra: dict) -> None:
        import mujoco

        self.mj, self.scn, self.extra = mujoco, scene, extra
        # looked up once: a frame draws hundreds of lines
        self._line = mujoco.mjtGeom.mjGEOM_LINE
        self._objgeom = mujoco.mjtObj.mjOBJ_GEOM
        self._decor = mujoco.mjtCatBit.mjCAT_DECOR
        self._z, self._eye = np.zeros(3), np.eye(3).ravel()

    def _next(self):
        scn = self.scn
        if scn.ngeom >= scn.maxgeom:
            return None
        g = scn.geoms[scn.ngeom]
        g.segid = scn.ngeom
        scn.ngeom += 1
        return g

    def _tag(self, g, name: str) -> None:
        g.objtype = self._objgeom
        g.objid = self.extra[name]
        g.category = self._decor

    def line(self, name: str, a: np.ndarray, b: np.ndarray, width_px: float, rgba) -> None:
        """A screen-width line from a to b (3,) float arrays, m; rgba (4,) float32."""
        self.polyline(name, np.stack([a, b]), width_px, np.asarray([rgba], dtype=np.float32))

    def polyline(self, name: str, pts: np.ndarray, width_px: float, rgba: np.ndarray) -> None:
        """Lines through pts (K, 3) m; rgba (K - 1, 4) or (1, 4) float32, per segment."""
        mj, line, z, eye = self.mj, self._line, self._z, self._eye
        pts = np.ascontiguousarray(pts, dtype=np.float64)
        many = len(rgba) > 1
        for i in range(len(pts) - 1):
            g = self._next()
            if g is None:
                return
            mj.mjv_initGeom(g, line, z, z, eye, rgba[i if many else 0])
            mj.mjv_connector(g, line, width_px, pts[i], pts[i + 1])
            self._tag(g, name)

    def solid(self, name: str, gtype, size, pos, mat, rgba, dataid: int = -1) -> None:
        """A shaded geom; mat (3, 3) may carry a uniform scale (meshes have no size)."""
        g = self._next()
        if g is None:
            return
        self.mj.mjv_initGeom(
            g,
            gtype,
            np.asarray(size, float),
            np.asarray(pos, float),
            np.asarray(mat, float).ravel(),
            np.asarray(rgba, dtype=np.float32),
        )
        g.dataid = dataid
        self._tag(g, name)

    def parachute(
        self,
        apex_m,
        attach_m,
        cd_s_m2: float,
        phase: int,
        ejected: bool,
        canopy_mesh: int,
        mesh_frame: tuple[np.ndarray, np.ndarray],
    ) -> None:
        """Bag before line stretch, canopy and lines after it, and the riser.

        Args:
            apex_m, attach_m: (3,) parachute point mass and riser attachment, m.
            cd_s_m2: current S*C_D, m^2; phase: the engine's parachute phase (2 = lines
                stretched); ejected: the bag has left the payload.
            canopy_mesh: the unit canopy's mesh id; mesh_frame: its compiled offset
            (pos (3,), rotation (3, 3)) from the frame it was built in.
        """
        if not ejected:
            return  # stowed inside the payload
        mj = self.mj
        apex_m, attach_m = np.asarray(apex_m, float), np.asarray(attach_m, float)
        if phase < 2:
            rot = canopy.frame_along(attach_m - apex_m)
            self.solid(
                "bag",
                mj.mjtGeom.mjGEOM_CYLINDER,
                [canopy.BAG_DIAMETER_M / 2, canopy.BAG_LENGTH_M / 2, 0],
                apex_m,
                rot,
                BAG_RGBA,
            )
            self.line("riser", apex_m, attach_m, 3, RISER_RGBA)
            return
        rig = canopy.rigging(apex_m, attach_m, cd_s_m2)
        # MuJoCo stores a mesh recentred on its centroid and turned to its principal
        # axes (mesh_pos, mesh_quat): undo that to place the canopy's own frame.
        s_rot = rig["rot"] * rig["dp_m"]
        self.solid(
            "canopy",
            mj.mjtGeom.mjGEOM_MESH,
            [1, 1, 1],
            apex_m + s_rot @ mesh_frame[0],
            s_rot @ mesh_frame[1],
            CANOPY_RGBA,
            dataid=canopy_mesh,
        )
        for p in rig["skirt"]:
            self.line("suspension_lines", p, rig["confluence"], 1.5, LINE_RGBA)
        self.line("riser", rig["confluence"], attach_m, 3, RISER_RGBA)

    def trail(self, body: str, pts_m: np.ndarray, width_px: float = 3.0) -> None:
        """A trail through pts_m (K, 3), oldest first, fading towards the oldest."""
        k = len(pts_m)
        rgba = np.empty((k - 1, 4), dtype=np.float32)
        rgba[:, :3] = TRAIL_RGBA[body]
        rgba[:, 3] = 0.9 * np.arange(1, k) / (k - 1)
        self.polyline(f"trail_{body}", pts_m, width_px, rgba)

    def ring(self, centre_m, e1, e2, radius_m: float, rgba, width_px: float = 2.0) -> None:
        """A circle of radius_m about centre_m in the plane of unit vectors e1, e2 (3,)."""
        th = np.linspace(0, 2 * np.pi, RING_SEGMENTS + 1)
        pts = centre_m + radius_m * (np.outer(np.cos(th), e1) + np.outer(np.sin(th), e2))
        self.polyline("rings", pts, width_px, np.asarray([rgba], dtype=np.float32))
