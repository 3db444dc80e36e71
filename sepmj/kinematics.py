"""Position kinematics of the vehicle in numpy, batched over N worlds.

The engine steps MuJoCo without recomputing the position stage at the new
state (that would cost about half a step again); the few derived quantities the
force models need follow from qpos in closed form, since every body hangs off
the world by a free joint or three world-aligned slides:

    xmat  = R(quat)                   xpos  = qpos position (free) or body_pos + slides
    xipos = xpos + xmat @ body_ipos   site  = xpos(body) + xmat(body) @ site_pos
    spatial tendon length = sum of its site-to-site segment lengths

Arrays have MuJoCo's layouts: (N, nbody, 3), (N, nbody, 9), (N, nsite, 3),
(N, ntendon).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np


def quat_to_mat(q: np.ndarray) -> np.ndarray:
    """Rotation matrices of unit w-first quaternions. (N, 4) -> (N, 9), row-major."""
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    out = np.empty((len(q), 9))
    out[:, 0] = 1 - 2 * (y * y + z * z)
    out[:, 1] = 2 * (x * y - w * z)
    out[:, 2] = 2 * (x * z + w * y)
    out[:, 3] = 2 * (x * y + w * z)
    out[:, 4] = 1 - 2 * (x * x + z * z)
    out[:, 5] = 2 * (y * z - w * x)
    out[:, 6] = 2 * (x * z - w * y)
    out[:, 7] = 2 * (y * z + w * x)
    out[:, 8] = 1 - 2 * (x * x + y * y)
    return out


@dataclass(frozen=True)
class Layout:
    """What of the model the closed forms need, resolved once."""

    free: tuple[tuple[int, int], ...]  # (body, qposadr) of free-joint bodies
    slide: tuple[tuple[int, int], ...]  # (body, qposadr of its x slide) of slide bodies
    body_pos: np.ndarray  # (nbody, 3)
    site_body: np.ndarray  # (nsite,)
    site_pos: np.ndarray  # (nsite, 3)
    tendon_sites: tuple[tuple[int, ...], ...]  # site ids of each spatial tendon
    nbody: int

    @classmethod
    def of(cls, m: mujoco.MjModel, sites: tuple[int, ...] | None = None) -> Layout:
        """The layout of m; only `sites` (and the tendons' sites) are computed."""
        free, slide = [], []
        for b in range(1, m.nbody):
            j = m.body_jntadr[b]
            if m.body_jntnum[b] == 1 and m.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE:
                free.append((b, int(m.jnt_qposadr[j])))
            elif m.body_jntnum[b] == 3 and all(
                m.jnt_type[j + k] == mujoco.mjtJoint.mjJNT_SLIDE
                and np.allclose(m.jnt_axis[j + k], np.eye(3)[k])
                for k in range(3)
            ):
                slide.append((b, int(m.jnt_qposadr[j])))
            else:
                raise ValueError(f"body {b}: only free joints or x/y/z slides are supported")
            if m.body_parentid[b] != 0:
                raise ValueError(f"body {b} must be a child of the world")
        tendons = []
        for t in range(m.ntendon):
            adr, num = m.tendon_adr[t], m.tendon_num[t]
            if not all(m.wrap_type[adr + k] == mujoco.mjtWrap.mjWRAP_SITE for k in range(num)):
                raise ValueError(f"tendon {t}: only site-to-site spatial tendons are supported")
            tendons.append(tuple(int(m.wrap_objid[adr + k]) for k in range(num)))
        return cls(
            tuple(free),
            tuple(slide),
            m.body_pos.copy(),
            m.site_bodyid.copy(),
            m.site_pos.copy(),
            tuple(tendons),
            m.nbody,
        )


@dataclass
class Kinematics:
    """Derived position quantities of N worlds."""

    xpos: np.ndarray
    xmat: np.ndarray
    xquat: np.ndarray
    xipos: np.ndarray
    site_xpos: np.ndarray
    ten_length: np.ndarray


def kinematics(lay: Layout, qpos: np.ndarray, body_ipos: np.ndarray) -> Kinematics:
    """Closed-form position kinematics.

    Args:
        lay: the model's layout.
        qpos: (N, nq).
        body_ipos: (N, nbody, 3) or (nbody, 3) body CoM offsets, local frames.
    """
    n = len(qpos)
    xpos = np.zeros((n, lay.nbody, 3))
    xmat = np.zeros((n, lay.nbody, 9))
    xmat[:, :, 0] = xmat[:, :, 4] = xmat[:, :, 8] = 1.0
    xquat = np.zeros((n, lay.nbody, 4))
    xquat[:, :, 0] = 1.0
    xipos = np.zeros((n, lay.nbody, 3))
    site = np.full((n, len(lay.site_body), 3), np.nan)
    ipos = np.broadcast_to(body_ipos, (n, lay.nbody, 3))
    for b, a in lay.free:
        p = np.ascontiguousarray(qpos[:, a : a + 3])
        q = qpos[:, a + 3 : a + 7]
        q = q / np.sqrt(q[:, 0:1] ** 2 + q[:, 1:2] ** 2 + q[:, 2:3] ** 2 + q[:, 3:4] ** 2)
        r = quat_to_mat(q)  # (n, 9), contiguous; columns r[:, c::3]
        c0, c1, c2 = r[:, 0::3], r[:, 1::3], r[:, 2::3]
        xpos[:, b], xquat[:, b], xmat[:, b] = p, q, r
        ib = np.ascontiguousarray(ipos[:, b])
        xipos[:, b] = p + c0 * ib[:, 0:1] + c1 * ib[:, 1:2] + c2 * ib[:, 2:3]
        for s_ in np.nonzero(lay.site_body == b)[0]:
            p0, p1, p2 = lay.site_pos[s_]
            site[:, s_] = p + c0 * p0 + c1 * p1 + c2 * p2
    for b, a in lay.slide:
        p = lay.body_pos[b] + qpos[:, a : a + 3]
        xpos[:, b] = p
        xipos[:, b] = p + ipos[:, b]
        for s_ in np.nonzero(lay.site_body == b)[0]:
            site[:, s_] = p + lay.site_pos[s_]
    ten = np.zeros((n, len(lay.tendon_sites)))
    for t, sites in enumerate(lay.tendon_sites):
        for s0, s1 in zip(sites, sites[1:], strict=False):
            d = site[:, s1] - site[:, s0]
            ten[:, t] += np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] + d[:, 2] * d[:, 2])
    return Kinematics(xpos, xmat, xquat, xipos, site, ten)
