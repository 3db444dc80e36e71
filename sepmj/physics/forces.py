"""The one adapter between force models and MuJoCo: loads to `xfrc_applied`.

Force models return world-frame forces at points; MuJoCo's `xfrc_applied` wants,
per body, a force at the body's CoM and a torque. A force F at point p adds the
moment (p - xipos) x F, exactly as `mj_applyFT` does.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def add_point(xf, body, fx, fy, fz, px, py, pz, com):
    """A force F = (fx, fy, fz) at point p on one world's body (the one kernel).

    Args:
        xf: (nbody, 6) one world's xfrc_applied, accumulated into.
        body: body id.
        fx, fy, fz: N, world frame; px, py, pz: m, world frame.
        com: (3,) m, the body's CoM (xipos); the moment (p - com) x F is added.
    """
    rx, ry, rz = px - com[0], py - com[1], pz - com[2]
    xf[body, 0] += fx
    xf[body, 1] += fy
    xf[body, 2] += fz
    xf[body, 3] += ry * fz - rz * fy
    xf[body, 4] += rz * fx - rx * fz
    xf[body, 5] += rx * fy - ry * fx


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _add(xfrc, body, force, point, com, moment, has_moment):
    for n in range(xfrc.shape[0]):
        add_point(
            xfrc[n], body, force[n, 0], force[n, 1], force[n, 2],
            point[n, 0], point[n, 1], point[n, 2], com[n],
        )  # fmt: skip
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
