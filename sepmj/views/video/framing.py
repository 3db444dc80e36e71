"""Cameras: a wide view that frames everything, close-ups that follow one body.

All views look from the starboard side (along +y, so downrange is to the
right and up is up) and a little from above, so the wide view has the ground
behind the stages and the sky above the horizon.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

WIDE_ELEVATION_DEG = -10.0  # low enough to put the ground behind, high enough to keep sky
CLOSEUP_ELEVATION_DEG = -10.0
AZIMUTH_DEG = 90.0  # camera on the -y side looking along +y: downrange to the right
WIDE_MIN_SPAN_M = 14.0  # the wide view never zooms closer than the clamped stack
WIDE_SMOOTH_S = 0.4  # the wide view's zoom follows the separation over this window
BODY_MARGIN_M = 3.0  # half a stage beyond each CG


@dataclass(frozen=True)
class View:
    """A free camera: where it looks, how far, from which direction (MuJoCo's terms)."""

    lookat_m: tuple[float, float, float]
    distance_m: float
    azimuth_deg: float = AZIMUTH_DEG
    elevation_deg: float = CLOSEUP_ELEVATION_DEG

    def apply(self, cam) -> None:
        """Set an MjvCamera to this view."""
        import mujoco

        cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        cam.lookat[:] = self.lookat_m
        cam.distance = self.distance_m
        cam.azimuth = self.azimuth_deg
        cam.elevation = self.elevation_deg


def basis(azimuth_deg: float, elevation_deg: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unit forward, right and up vectors (3,) of a free camera, world frame."""
    a, e = np.radians(azimuth_deg), np.radians(elevation_deg)
    fwd = np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])
    right = np.cross(fwd, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    return fwd, right, np.cross(right, fwd)


def distance_for_field(field_w_m: float, aspect: float, fovy_deg: float) -> float:
    """Camera distance, m, at which a field field_w_m wide fills the view's width."""
    return 0.5 * field_w_m / (aspect * np.tan(np.radians(fovy_deg) / 2))


def px_per_m(distance_m: float, height_px: int, fovy_deg: float) -> float:
    """Image scale at the look-at point's depth, pixels per metre."""
    return height_px / (2 * distance_m * np.tan(np.radians(fovy_deg) / 2))


def wide_views(
    points_m: np.ndarray,
    aspect: float,
    fovy_deg: float,
    free: tuple[float, float, float, float],
    dt_s: float,
    *,
    margin_m: float = BODY_MARGIN_M,
    min_span_m: float = WIDE_MIN_SPAN_M,
) -> list[View]:
    """The wide view at every trace sample, zoom smoothed over WIDE_SMOOTH_S.

    Args:
        points_m: (T, P, 3) points to keep in view (CGs), world frame, m.
        aspect: view width / height.
        fovy_deg: vertical field of view, deg.
        free: (left, top, right, bottom) fractions of the view the points must stay
            within (the HUD and the insets cover the rest).
        dt_s: trace interval, s.
        margin_m: room kept beyond each point (half a body), m.
        min_span_m: the view is never narrower than this, m.

    Returns:
        T views.
    """
    _, right, up = basis(AZIMUTH_DEG, WIDE_ELEVATION_DEG)
    lo, hi = points_m.min(axis=1), points_m.max(axis=1)
    centre = 0.5 * (lo + hi)  # (T, 3)
    rel = points_m - centre[:, None, :]
    half_r = np.abs(rel @ right).max(axis=1) + margin_m
    half_u = np.abs(rel @ up).max(axis=1) + margin_m
    left, top, rgt, bottom = free
    tan_y = np.tan(np.radians(fovy_deg) / 2)
    tan_x = aspect * tan_y
    need = np.maximum(
        half_r / (0.9 * (rgt - left) * tan_x), half_u / (0.9 * (bottom - top) * tan_y)
    )
    need = np.maximum(need, distance_for_field(min_span_m, aspect, fovy_deg))
    w = max(1, int(round(WIDE_SMOOTH_S / dt_s)))
    padded = np.pad(need, (w, w), mode="edge")
    dist = np.array([padded[k : k + 2 * w + 1].max() for k in range(len(need))])
    kernel = np.ones(w) / w
    dist = np.convolve(np.pad(dist, (w // 2, w - 1 - w // 2), mode="edge"), kernel, "valid")
    # shift the look-at so the points' centre sits in the middle of the free area
    sx = (0.5 * (left + rgt) - 0.5) * 2 * tan_x * dist
    sy = (0.5 - 0.5 * (top + bottom)) * 2 * tan_y * dist
    look = centre - right[None, :] * sx[:, None] - up[None, :] * sy[:, None]
    return [
        View(tuple(look[k]), float(dist[k]), AZIMUTH_DEG, WIDE_ELEVATION_DEG)
        for k in range(len(need))
    ]


def closeup(point_m: np.ndarray, field_w_m: float, aspect: float, fovy_deg: float) -> View:
    """A close-up centred on point_m whose width spans field_w_m at that depth."""
    return View(
        tuple(np.asarray(point_m, dtype=float)),
        distance_for_field(field_w_m, aspect, fovy_deg),
        AZIMUTH_DEG,
        CLOSEUP_ELEVATION_DEG,
    )


def project(glcam, p_m: np.ndarray, width: int, height: int) -> tuple[float, float, float]:
    """Pixel (u, v) from the top left, and depth (m), of world points for an mjvGLCamera.

    Args:
        glcam: `scene.camera[0]` after `update_scene`.
        p_m: (3,) or (P, 3) world points, m.

    Returns:
        u, v, z as floats or (P,) arrays; u, v are nan behind the camera.
    """
    pos, fwd, up = np.array(glcam.pos), np.array(glcam.forward), np.array(glcam.up)
    right = np.cross(fwd, up)
    rel = np.asarray(p_m, dtype=float) - pos
    z = rel @ fwd
    near, top, bottom = glcam.frustum_near, glcam.frustum_top, glcam.frustum_bottom
    half_w = 0.5 * (top - bottom) * width / height
    with np.errstate(divide="ignore", invalid="ignore"):
        x = (rel @ right) * near / z
        y = (rel @ up) * near / z
        u = np.where(z > 0, (x + half_w) / (2 * half_w) * width, np.nan)
        v = np.where(z > 0, (top - y) / (top - bottom) * height, np.nan)
    return u, v, z


def project_view(
    view: View, p_m: np.ndarray, width: int, height: int, fovy_deg: float
) -> tuple[np.ndarray, np.ndarray]:
    """Pixel (u, v) from the top left of world points (P, 3) seen by a free camera
    `view` (no GL needed: as `project` with the camera MuJoCo makes of the view).

    Returns:
        u, v (P,) floats, nan behind the camera.
    """
    fwd, right, up = basis(view.azimuth_deg, view.elevation_deg)
    eye = np.asarray(view.lookat_m, dtype=float) - view.distance_m * fwd
    rel = np.atleast_2d(np.asarray(p_m, dtype=float)) - eye
    z = rel @ fwd
    f = height / (2 * np.tan(np.radians(fovy_deg) / 2))
    with np.errstate(divide="ignore", invalid="ignore"):
        u = np.where(z > 0, width / 2 + f * (rel @ right) / z, np.nan)
        v = np.where(z > 0, height / 2 - f * (rel @ up) / z, np.nan)
    return u, v
