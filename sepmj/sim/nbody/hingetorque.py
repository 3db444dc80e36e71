"""A hinge's torque about its axis from its angle and rate (`sepmj.core.vparts.Joint`):

    torque = torque_n_m + interp(theta, torque_angle_deg, torque_angle_n_m)
             - stiffness_n_m_rad (theta - free_angle_deg) - damping_n_m_s_rad theta'

theta from `kernel.hinge_angles` at the step's start, theta' the body's
angular velocity about the axis relative to the parent's, at the step's start.
`HingeTorques.update` writes the (N, H) torque that the force pass
(`kernel.force_pass`'s h_torque) applies on the body and, reacted, on the parent.
"""

from __future__ import annotations

import numba
import numpy as np

from sepmj.sim.nbody.build import hinge_axis

# Per-hinge per-world parameters, columns of prm (N, H, len(COLUMNS)).
COLUMNS = ("torque_n_m", "stiffness_n_m_rad", "free_angle_deg", "damping_n_m_s_rad")


@numba.njit(cache=True, nogil=True, error_model="numpy")
def hinge_torques(qvel, xmat, h_int, h_axis, prm, tab, ntab, angle_deg, out):
    """Each hinge's torque about its axis, N m, into out (N, H).

    Args:
        qvel (N, nv); xmat (N, nbody, 9): the state at the step's start.
        h_int (H, 5): body id, parent id, body qvel address, parent qvel address,
            parent dof (6: it turns; 3: a point mass, no rate).
        h_axis (H, 3): the axis, body frame, unit.
        prm (N, H, 4): COLUMNS.
        tab (H, 2, L): the torque-angle tables, deg and N m; ntab (H,) their rows
            (0: none).
        angle_deg (N, H): the hinge angles.
    """
    for w in range(qvel.shape[0]):
        for k in range(h_int.shape[0]):
            th = angle_deg[w, k]
            tq = prm[w, k, 0]
            n = ntab[k]
            if n >= 2:
                tq += np.interp(th, tab[k, 0, :n], tab[k, 1, :n])
            if prm[w, k, 1] != 0.0:
                tq -= prm[w, k, 1] * np.radians(th - prm[w, k, 2])
            if prm[w, k, 3] != 0.0:
                bid, par, db, dp = h_int[k, 0], h_int[k, 1], h_int[k, 2], h_int[k, 3]
                a0, a1, a2 = h_axis[k, 0], h_axis[k, 1], h_axis[k, 2]
                rate = qvel[w, db + 3] * a0 + qvel[w, db + 4] * a1 + qvel[w, db + 5] * a2
                if h_int[k, 4] == 6:  # minus the parent's rate about the axis, world frame
                    px, py, pz = qvel[w, dp + 3], qvel[w, dp + 4], qvel[w, dp + 5]
                    for i in range(3):
                        wp = (
                            xmat[w, par, 3 * i] * px
                            + xmat[w, par, 3 * i + 1] * py
                            + xmat[w, par, 3 * i + 2] * pz
                        )
                        ax = (
                            xmat[w, bid, 3 * i] * a0
                            + xmat[w, bid, 3 * i + 1] * a1
                            + xmat[w, bid, 3 * i + 2] * a2
                        )
                        rate -= wp * ax
                tq -= prm[w, k, 3] * rate
            out[w, k] = tq


class HingeTorques:
    """The arrays of `hinge_torques` for an engine's joints (a ball's torque is 0).

    Args:
        eng: the `VehicleEngine` (its sc, n, compiled and value()).
    """

    def __init__(self, eng) -> None:
        sc, c, n = eng.sc, eng.compiled, eng.n
        joints = sc.joints
        self.h_int = np.zeros((len(joints), 5), np.int64)
        self.axis = np.zeros((len(joints), 3))
        self.prm = np.zeros((n, len(joints), len(COLUMNS)))
        rows = max([len(j.torque_angle_deg) for j in joints] + [2])
        self.tab = np.zeros((len(joints), 2, rows))
        self.ntab = np.zeros(len(joints), np.int64)
        for k, j in enumerate(joints):
            parent = sc.body(j.parent)
            self.h_int[k] = (
                c.body[j.body], c.body[j.parent], c.qvel_adr[j.body], c.qvel_adr[j.parent],
                parent.dof,
            )  # fmt: skip
            if j.kind != "hinge":
                continue
            self.axis[k] = hinge_axis(j)
            for i, col in enumerate(COLUMNS):
                self.prm[:, k, i] = eng.value(f"joints.{j.name}.{col}")
            m = len(j.torque_angle_deg)
            self.ntab[k] = m
            self.tab[k, 0, :m], self.tab[k, 1, :m] = j.torque_angle_deg, j.torque_angle_n_m
        # a spring, a damper or a table in any world (a dispersed stiffness included)
        self.active = bool(self.prm[:, :, 1].any() or self.prm[:, :, 3].any() or self.ntab.any())

    def update(self, sim, qvel: np.ndarray, angle_deg: np.ndarray, out: np.ndarray) -> None:
        """Each hinge's torque (N, H) into out, at the attitudes of sim and the
        velocities qvel (N, nv): the velocities the loads are read at
        (`sepmj.sim.nbody.midstep`)."""
        hinge_torques(
            qvel, sim.xmat, self.h_int, self.axis, self.prm, self.tab, self.ntab,
            angle_deg, out,
        )  # fmt: skip
