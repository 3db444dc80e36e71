"""The one adapter between force models and MuJoCo: loads to `xfrc_applied`.

Force models return world-frame forces at points; MuJoCo's `xfrc_applied` wants,
per body, a force at the body's CoM and a torque. A force F at point p adds the
moment (p - xipos) x F, exactly as `mj_applyFT` does.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, nogil=True)
def _add(xfrc, body, force, point, com, moment, has_moment):
    for n in range(xfrc.shape[0]):
        rx = point[n, 0] - com[n, 0]
        ry = point[n, 1] - com[n, 1]
        rz = point[n, 2] - com[n, 2]
        fx, fy, fz = force[n, 0], force[n, 1], force[n, 2]
        xfrc[n, body, 0] += fx
        xfrc[n, body, 1] += fy
        xfrc[n, body, 2] += fz
        xfrc[n, body, 3] += ry * fz - rz * fy
        xfrc[n, body, 4] += rz * fx - rx * fz
        xfrc[n, body, 5] += rx * fy - ry * fx
        if has_moment:
            xfrc[n, body, 3] += moment[n, 0]
            xfrc[n, body, 4] += moment[n, 1]
            xfrc[n, body, 5] += moment[n, 2]


class Loads:
    """Accumulates loads of N worlds into an (N, nbody, 6) xfrc_applied array.

    Args:
        n: number of worlds.
        nbody: bodies in the model (world included).
    """

    def __init__(self, n: int, nbody: int) -> None:
        self.xfrc = np.zeros((n, nbody, 6))

    def clear(self) -> None:
        self.xfrc[:] = 0.0

    def add_at_com(self, body: int, force_n: np.ndarray) -> None:
        """A force through the body's CoM. force_n: (N, 3) N, world frame."""
        self.xfrc[:, body, :3] += force_n

    def add(
        self,
        body: int,
        force_n: np.ndarray,
        point_m: np.ndarray,
        com_m: np.ndarray,
        moment_nm: np.ndarray | None = None,
    ) -> None:
        """A force at a point, plus an optional pure moment.

        Args:
            body: body id.
            force_n: (N, 3) N, world frame.
            point_m: (N, 3) m, where it acts, world frame.
            com_m: (N, 3) m, the body's CoM (MjData.xipos), world frame.
            moment_nm: (N, 3) N m, world frame, or None.
        """
        f = np.ascontiguousarray(force_n, dtype=float)
        m = f if moment_nm is None else np.ascontiguousarray(moment_nm, dtype=float)
        _add(
            self.xfrc,
            body,
            f,
            np.ascontiguousarray(point_m, dtype=float),
            np.ascontiguousarray(com_m, dtype=float),
            m,
            moment_nm is not None,
        )
