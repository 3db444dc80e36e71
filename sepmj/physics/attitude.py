"""Attitude: 3-2-1 Euler angles, direction-cosine matrices and quaternions.

Conventions of `sepmj.physics.wgs84` (axes as columns of the matrices;
quaternions w first, MuJoCo's: the rotation that takes body coordinates to the
reference frame's). Pure numpy, broadcasting over leading axes; angles in
names ending in _deg are degrees.
"""

from __future__ import annotations

import numpy as np


def dcm_from_euler321(
    yaw_deg: np.ndarray | float, pitch_deg: np.ndarray | float, roll_deg: np.ndarray | float
) -> np.ndarray:
    """C_ned_from_body of 3-2-1 Euler angles (yaw about z, then pitch about y', roll about x'').

    Args:
        yaw_deg, pitch_deg, roll_deg: (...) deg, attitude of the body relative to the
            reference (NED) frame.

    Returns:
        (..., 3, 3): v_ned = C @ v_body; the columns are the body axes in NED.
    """
    y, p, r = (np.radians(a) for a in (yaw_deg, pitch_deg, roll_deg))
    cy, sy, cp, sp, cr, sr = np.broadcast_arrays(
        np.cos(y), np.sin(y), np.cos(p), np.sin(p), np.cos(r), np.sin(r)
    )
    rows = [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
    return np.stack([np.stack(row, axis=-1) for row in rows], axis=-2)


def euler321_from_dcm(c_ned_body: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """3-2-1 Euler angles of C_ned_from_body (the inverse of `dcm_from_euler321`).

    Args:
        c_ned_body: (..., 3, 3), v_ned = C @ v_body.

    Returns:
        (yaw_deg, pitch_deg, roll_deg): (...) each; yaw and roll in (-180, 180], pitch in
        [-90, 90]. At pitch = +-90 deg yaw and roll are not separable; the split there
        is atan2's.
    """
    c = np.asarray(c_ned_body, dtype=float)
    pitch = -np.arcsin(np.clip(c[..., 2, 0], -1.0, 1.0))
    yaw = np.arctan2(c[..., 1, 0], c[..., 0, 0])
    roll = np.arctan2(c[..., 2, 1], c[..., 2, 2])
    return np.degrees(yaw), np.degrees(pitch), np.degrees(roll)


def dcm_from_quat(q_wxyz: np.ndarray) -> np.ndarray:
    """Rotation matrix of a quaternion (w, x, y, z), MuJoCo's convention.

    Args:
        q_wxyz: (..., 4), normalised here (any non-zero norm is accepted).

    Returns:
        (..., 3, 3): for a body quaternion, v_world = C @ v_body.
    """
    q = np.asarray(q_wxyz, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    rows = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ]
    return np.stack([np.stack(row, axis=-1) for row in rows], axis=-2)


def quat_from_dcm(c: np.ndarray) -> np.ndarray:
    """Quaternion (w, x, y, z) of a rotation matrix (Shepperd's method), w >= 0.

    Args:
        c: (..., 3, 3), a proper rotation.

    Returns:
        (..., 4), unit norm, with dcm_from_quat(q) == c.
    """
    c = np.asarray(c, dtype=float)
    tr = c[..., 0, 0] + c[..., 1, 1] + c[..., 2, 2]
    # four candidates, each well conditioned where its leading term is largest
    cand = np.stack(
        [
            np.stack(
                [1 + tr, c[..., 2, 1] - c[..., 1, 2], c[..., 0, 2] - c[..., 2, 0],
                 c[..., 1, 0] - c[..., 0, 1]], -1),
            np.stack(
                [c[..., 2, 1] - c[..., 1, 2], 1 + 2 * c[..., 0, 0] - tr,
                 c[..., 0, 1] + c[..., 1, 0], c[..., 0, 2] + c[..., 2, 0]], -1),
            np.stack(
                [c[..., 0, 2] - c[..., 2, 0], c[..., 0, 1] + c[..., 1, 0],
                 1 + 2 * c[..., 1, 1] - tr, c[..., 1, 2] + c[..., 2, 1]], -1),
            np.stack(
                [c[..., 1, 0] - c[..., 0, 1], c[..., 0, 2] + c[..., 2, 0],
                 c[..., 1, 2] + c[..., 2, 1], 1 + 2 * c[..., 2, 2] - tr], -1),
        ],
        axis=-2,
    )  # fmt: skip
    lead = np.stack([tr, c[..., 0, 0], c[..., 1, 1], c[..., 2, 2]], -1)
    k = np.argmax(lead, axis=-1)
    q = np.take_along_axis(cand, k[..., None, None], axis=-2)[..., 0, :]
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return np.where(q[..., :1] < 0.0, -q, q)
