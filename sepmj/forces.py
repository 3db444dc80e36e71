"""The one adapter between force models and MuJoCo: loads to `xfrc_applied`.

Force models return world-frame forces at points; MuJoCo's `xfrc_applied` wants,
per body, a force at the body's CoM and a torque. A force F at point p adds the
moment (p - xipos) x F, exactly as `mj_applyFT` does.
"""

from __future__ import annotations

import numpy as np

from sepmj import vec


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
        self.xfrc[:, body, :3] += force_n
        self.xfrc[:, body, 3:] += vec.cross(point_m - com_m, force_n)
        if moment_nm is not None:
            self.xfrc[:, body, 3:] += moment_nm
