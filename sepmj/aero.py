"""Stage aerodynamics from coefficient tables, batched over N worlds.

Body axes: x along the vehicle axis, nose forwards. The air-relative velocity in
body axes v_b = (u, v, w) gives the total incidence a_t = atan2(|(v, w)|, u) and
the crossflow direction e_c = (0, v, w)/|(v, w)|. With q = rho |v_b|^2 / 2:

* axial force  -q S C_A x_b, normal force -q S C_N e_c, both acting at the moment
  reference point;
* moment about that point q S D C_m (e_c x x_b) (C_m < 0 restores), plus damping
  q S D (D / 2V) (C_lp p, C_mq q, C_mq r) and roll q S D C_l0 x_b.

Body-axis coefficients C_Y, C_N (paper Eq. 5.2) and C_l, C_m, C_n (Eq. 5.5) follow
from the incidence-plane ones; `AeroResult` reports them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sepmj import vec
from sepmj.scenario import Aero


@dataclass(frozen=True)
class AeroTable:
    """Tables of one stage as arrays: C_A, C_N, C_m stacked (3, n_mach, n_alpha)."""

    mach: np.ndarray
    alpha_rad: np.ndarray
    planes: np.ndarray
    damping: np.ndarray  # (3, n_mach): C_mq, C_lp, C_l0

    @classmethod
    def from_scenario(cls, a: Aero) -> AeroTable:
        return cls(
            mach=np.asarray(a.mach, dtype=float),
            alpha_rad=np.radians(np.asarray(a.alpha_deg, dtype=float)),
            planes=np.stack([np.asarray(t, dtype=float) for t in (a.ca, a.cn, a.cm)]),
            damping=np.stack([np.asarray(t, dtype=float) for t in (a.cmq, a.clp, a.cl0)]),
        )


def _bracket(grid: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lower index and weight of x in grid, clamped to its ends. (N,) each."""
    xc = np.clip(x, grid[0], grid[-1])
    i = np.clip(np.searchsorted(grid, xc, side="right") - 1, 0, len(grid) - 2)
    w = (xc - grid[i]) / (grid[i + 1] - grid[i])
    return i, w


def interp_tables(tab: AeroTable, mach: np.ndarray, alpha_rad: np.ndarray):
    """Bilinear interpolation, held constant outside the grid.

    Args:
        tab: the stage's tables.
        mach: (N,) Mach number.
        alpha_rad: (N,) total incidence, rad, in [0, pi].

    Returns:
        planes (3, N): C_A, C_N, C_m; damping (3, N): C_mq, C_lp, C_l0.
    """
    i, wi = _bracket(tab.mach, mach)
    j, wj = _bracket(tab.alpha_rad, alpha_rad)
    na = tab.planes.shape[2]
    flat = tab.planes.reshape(3, -1)
    k = i * na + j
    planes = (
        np.take(flat, k, axis=1) * ((1 - wi) * (1 - wj))
        + np.take(flat, k + na, axis=1) * (wi * (1 - wj))
        + np.take(flat, k + 1, axis=1) * ((1 - wi) * wj)
        + np.take(flat, k + na + 1, axis=1) * (wi * wj)
    )
    d = tab.damping
    damping = np.take(d, i, axis=1) * (1 - wi) + np.take(d, i + 1, axis=1) * wi
    return planes, damping


@dataclass(frozen=True)
class AeroResult:
    """Aerodynamic loads of one stage on N worlds.

    force_n, moment_nm: (N, 3) world frame; force acts at the moment reference
    point and moment is about that point. Scalars are (N,).
    """

    force_n: np.ndarray
    moment_nm: np.ndarray
    mach: np.ndarray
    q_pa: np.ndarray
    alpha_t_rad: np.ndarray
    axial_n: np.ndarray
    ca: np.ndarray


def aero_loads(
    tab: AeroTable,
    rot: np.ndarray,
    v_air_m_s: np.ndarray,
    omega_body_rad_s: np.ndarray,
    rho_kg_m3: np.ndarray,
    sound_m_s: np.ndarray,
    ref_area_m2: np.ndarray | float,
    ref_length_m: np.ndarray | float,
    ca_scale: np.ndarray | float,
) -> AeroResult:
    """Forces and moments of one stage.

    Args:
        tab: coefficient tables.
        rot: (N, 3, 3) body-to-world rotation (columns are body axes).
        v_air_m_s: (N, 3) m/s, stage velocity relative to the air, world frame.
        omega_body_rad_s: (N, 3) rad/s, body rates (p, q, r) in body axes.
        rho_kg_m3, sound_m_s: (N,) air density and speed of sound.
        ref_area_m2, ref_length_m: reference area S and length D, scalar or (N,).
        ca_scale: multiplier on C_A, scalar or (N,) (the paper's (C_A) dispersions).

    Returns:
        The loads; zero where the airspeed is zero.
    """
    vb = vec.rmatvec(rot, v_air_m_s)
    speed = vec.norm(vb)
    cross = np.hypot(vb[:, 1], vb[:, 2])
    alpha = np.arctan2(cross, vb[:, 0])
    safe_cross = np.where(cross > 0, cross, 1.0)
    ec = np.zeros_like(vb)
    ec[:, 1] = np.where(cross > 0, vb[:, 1] / safe_cross, 0.0)
    ec[:, 2] = np.where(cross > 0, vb[:, 2] / safe_cross, 0.0)
    mach = speed / sound_m_s
    q = 0.5 * rho_kg_m3 * speed**2
    planes, damp = interp_tables(tab, mach, alpha)
    ca = planes[0] * ca_scale
    cn, cm = planes[1], planes[2]
    qs = q * ref_area_m2
    f_body = -qs[:, None] * (ca[:, None] * np.array([1.0, 0.0, 0.0]) + cn[:, None] * ec)
    # e_c x x_b in body axes = (0, ec_z, -ec_y)
    m_dir = np.stack([np.zeros_like(alpha), ec[:, 2], -ec[:, 1]], axis=1)
    qsd = qs * ref_length_m
    half = np.where(speed > 0, ref_length_m / (2.0 * np.where(speed > 0, speed, 1.0)), 0.0)
    cmq, clp, cl0 = damp
    m_body = qsd[:, None] * (
        cm[:, None] * m_dir + (half[:, None] * np.stack([clp, cmq, cmq], axis=1)) * omega_body_rad_s
    )
    m_body[:, 0] += qsd * cl0
    return AeroResult(
        force_n=vec.matvec(rot, f_body),
        moment_nm=vec.matvec(rot, m_body),
        mach=mach,
        q_pa=q,
        alpha_t_rad=alpha,
        axial_n=qs * ca,
        ca=ca,
    )
