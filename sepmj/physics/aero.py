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

import numba
import numpy as np

from sepmj.core.schema import Aero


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


@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _bracket(grid: np.ndarray, x: float) -> tuple[int, float]:
    """Lower index and weight of x in grid (increasing), clamped to its ends."""
    n = grid.shape[0]
    if x <= grid[0]:
        return 0, 0.0
    if x >= grid[n - 1]:
        return n - 2, 1.0
    i = 0
    while grid[i + 1] <= x:  # grids are a dozen points: a scan beats bisection
        i += 1
    return i, (x - grid[i]) / (grid[i + 1] - grid[i])


@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _interp(tab_mach, tab_alpha, planes, damping, mach, alpha, out):
    """Bilinear C_A, C_N, C_m and linear C_mq, C_lp, C_l0 at one (mach, alpha).

    Writes out[0:6]; held constant outside the grid.
    """
    i, wi = _bracket(tab_mach, mach)
    j, wj = _bracket(tab_alpha, alpha)
    for c in range(3):
        out[c] = (
            planes[c, i, j] * (1 - wi) * (1 - wj)
            + planes[c, i + 1, j] * wi * (1 - wj)
            + planes[c, i, j + 1] * (1 - wi) * wj
            + planes[c, i + 1, j + 1] * wi * wj
        )
        out[3 + c] = damping[c, i] * (1 - wi) + damping[c, i + 1] * wi


def interp_tables(tab: AeroTable, mach: np.ndarray, alpha_rad: np.ndarray):
    """Bilinear interpolation, held constant outside the grid.

    Args:
        tab: the stage's tables.
        mach: (N,) Mach number.
        alpha_rad: (N,) total incidence, rad, in [0, pi].

    Returns:
        planes (3, N): C_A, C_N, C_m; damping (3, N): C_mq, C_lp, C_l0.
    """
    mach = np.ascontiguousarray(mach, dtype=float)
    alpha_rad = np.ascontiguousarray(alpha_rad, dtype=float)
    out = np.empty((len(mach), 6))
    for k in range(len(mach)):
        _interp(tab.mach, tab.alpha_rad, tab.planes, tab.damping, mach[k], alpha_rad[k], out[k])
    return out[:, :3].T.copy(), out[:, 3:].T.copy()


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


@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def stage_loads_at(
    mach_grid,
    alpha_grid,
    planes,
    damping,
    r,
    vx,
    vy,
    vz,
    p,
    q,
    rr,
    rho,
    sound,
    area,
    length,
    ca_scale,
    c,
    force,
    moment,
):
    """The loads of one stage in one world (the one kernel); formulas in `aero_loads`.

    Args:
        mach_grid, alpha_grid, planes, damping: the stage's `AeroTable` arrays.
        r: (3, 3) body-to-world rotation; vx, vy, vz: m/s, air-relative velocity,
            world frame; p, q, rr: rad/s, body rates in body axes.
        rho, sound, area, length, ca_scale: kg/m^3, m/s, m^2, m, C_A multiplier.
        c: (6,) scratch; force, moment: (3,) outputs, N and N m, world frame.

    Returns:
        (Mach, dynamic pressure Pa, total incidence rad, axial force N, C_A).
    """
    # body-axis airspeed: R^T v
    u = r[0, 0] * vx + r[1, 0] * vy + r[2, 0] * vz
    v = r[0, 1] * vx + r[1, 1] * vy + r[2, 1] * vz
    w = r[0, 2] * vx + r[1, 2] * vy + r[2, 2] * vz
    speed = np.sqrt(u * u + v * v + w * w)
    cross = np.sqrt(v * v + w * w)
    a = np.arctan2(cross, u)
    ecy = v / cross if cross > 0 else 0.0
    ecz = w / cross if cross > 0 else 0.0
    m_ = speed / sound
    qq = 0.5 * rho * speed * speed
    _interp(mach_grid, alpha_grid, planes, damping, m_, a, c)
    c_a = c[0] * ca_scale
    qs = qq * area
    qsd = qs * length
    half = length / (2.0 * speed) if speed > 0 else 0.0
    # body-frame force -qS (C_A x + C_N e_c); moment qSD (C_m (e_c x x) + damping)
    fb0, fb1, fb2 = -qs * c_a, -qs * c[1] * ecy, -qs * c[1] * ecz
    mb0 = qsd * (half * c[4] * p + c[5])
    mb1 = qsd * (c[2] * ecz + half * c[3] * q)
    mb2 = qsd * (-c[2] * ecy + half * c[3] * rr)
    for i in range(3):
        force[i] = r[i, 0] * fb0 + r[i, 1] * fb1 + r[i, 2] * fb2
        moment[i] = r[i, 0] * mb0 + r[i, 1] * mb1 + r[i, 2] * mb2
    return m_, qq, a, qs * c_a, c_a


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _loads_kernel(
    mach_grid,
    alpha_grid,
    planes,
    damping,
    rot,
    v_air,
    omega,
    rho,
    sound,
    area,
    length,
    ca_scale,
    force,
    moment,
    mach,
    q,
    alpha,
    axial,
    ca,
):
    """The loads of one stage in N worlds."""
    c = np.empty(6)
    for n in range(rot.shape[0]):
        mach[n], q[n], alpha[n], axial[n], ca[n] = stage_loads_at(
            mach_grid,
            alpha_grid,
            planes,
            damping,
            rot[n],
            v_air[n, 0],
            v_air[n, 1],
            v_air[n, 2],
            omega[n, 0],
            omega[n, 1],
            omega[n, 2],
            rho[n],
            sound[n],
            area[n],
            length[n],
            ca_scale[n],
            c,
            force[n],
            moment[n],
        )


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

    Compiled (numba) over the N worlds: at a few thousand worlds the numpy
    form of these formulas spent more time than MuJoCo's step itself.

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
    n = len(rot)

    def arr(x, shape):
        return np.ascontiguousarray(np.broadcast_to(np.asarray(x, dtype=float), shape))

    force, moment = np.empty((n, 3)), np.empty((n, 3))
    mach, q, alpha, axial, ca = (np.empty(n) for _ in range(5))
    _loads_kernel(
        tab.mach,
        tab.alpha_rad,
        tab.planes,
        tab.damping,
        arr(rot, (n, 3, 3)),
        arr(v_air_m_s, (n, 3)),
        arr(omega_body_rad_s, (n, 3)),
        arr(rho_kg_m3, (n,)),
        arr(sound_m_s, (n,)),
        arr(ref_area_m2, (n,)),
        arr(ref_length_m, (n,)),
        arr(ca_scale, (n,)),
        force,
        moment,
        mach,
        q,
        alpha,
        axial,
        ca,
    )
    return AeroResult(force, moment, mach, q, alpha, axial, ca)
