"""Proximity aerodynamics: the dynamic-pressure ratio in a leading body's wake.

The far wake of a body of revolution, after Schlichting (Boundary-Layer Theory,
ch. "Free turbulent flows", the wake behind a body of revolution), from
Prandtl's mixing length l = beta b, b the wake's half-width:

* half-width             b     = K (C_D A x)^(1/3),         K   = (105 beta^2 / (2 pi))^(1/3)
* centreline defect      u1/U  = C (C_D A / x^2)^(1/3),     C   = K / (27 beta^2)
* profile                u/u1  = (1 - (r/b)^(3/2))^2,       r <= b; 0 beyond

x is the distance behind the body along the wake axis, A the body's base area
and C_D its drag coefficient on that area. The same equations for the plane
wake give Schlichting's printed constants b = 0.57 (C_D d x)^(1/2) and
u1/U = 0.98 (x / (C_D d))^(-1/2) from his beta = 0.18 (`plane_wake_constants`),
and the momentum integral of the profile returns the drag exactly: the two
checks the tests make. With beta = 0.18, K = 0.815 and C = 0.932.

The local dynamic pressure is q_wake/q_inf = (1 - u1/U)^2, at the free-stream
Mach number. Three additions of ours, each a scenario parameter:

* a virtual origin x0 (diameters): x is counted from x0 behind the base, so
  that the self-similar defect, infinite at x = 0, stays finite near the base;
* a floor on the ratio (min_q_ratio): the near wake's recirculation is not a
  far wake, and a ratio near 0 would mean a body in dead air;
* a compressibility factor on the half-width against Mach, k(M) (default 1:
  the incompressible wake): b -> k b, and by the momentum integral
  u1 -> u1 / k^2. Compressible shear layers grow slower (k < 1 deepens and
  narrows the wake); no published wake correlation was adopted for it.

Everything is in base diameters D: with A = pi D^2 / 4 and xi = x / D,
C_D A / x^2 = (pi / 4) C_D / xi^2, so the ratio depends on (xi, r/D, C_D, M) only.
The ratio is 1 outside the wake (r >= b) and more than AHEAD_BLEND_DIAMETERS
ahead of the base; between the base plane and there it returns linearly from the
base's value to 1, so that it is continuous across the plane (a trailing body
pressed against the base, its overlap the contact's compliance, is in the base
flow, not in free stream).
"""

from __future__ import annotations

import math

import numba
import numpy as np

BETA_SCHLICHTING = 0.18  # l / b, Schlichting's experimental value (plane wake)
# Ahead of the base plane the ratio returns linearly to 1 over this distance (base
# diameters). A step from the wake's value to 1 at the plane put a jump in the
# trailing body's drag at the contact surface itself: in a closed-up stack each
# millimetre of contact penetration switched the booster to free-stream drag, which
# kicked it off the payload, and the bounces (their energy set by the step) decided
# when the stack separated (wake d_rel(+3 s) 1.9 m at 4 ms, 6.3 m at 1 ms, 29 m at
# 0.25 ms). One diameter is ours: about the length of a base's shoulder expansion.
AHEAD_BLEND_DIAMETERS = 1.0
CANOPY_CD0 = 0.5  # a canopy's C_D on its nominal area S0 (as views/video/canopy.py)


def spread_constant(beta: float) -> float:
    """K in b = K (C_D A x)^(1/3) for mixing-length ratio beta."""
    return (105.0 * beta * beta / (2.0 * math.pi)) ** (1.0 / 3.0)


def defect_constant(beta: float) -> float:
    """C in u1/U = C (C_D A / x^2)^(1/3) for mixing-length ratio beta."""
    return spread_constant(beta) / (27.0 * beta * beta)


def plane_wake_constants(beta: float) -> tuple[float, float]:
    """Schlichting's plane-wake constants from the same analysis: b = K2 (C_D d x)^(1/2),
    u1/U = C2 (x / (C_D d))^(-1/2), K2 = sqrt(10) beta, C2 = sqrt(10) / (18 beta)."""
    return math.sqrt(10.0) * beta, math.sqrt(10.0) / (18.0 * beta)


def canopy_diameter_m(cd_s_m2: float | np.ndarray) -> float | np.ndarray:
    """Nominal canopy diameter D0 = sqrt(4 S C_D / (C_D0 pi)), m, from S C_D in m^2."""
    return np.sqrt(4.0 * np.asarray(cd_s_m2) / (CANOPY_CD0 * np.pi))


@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _factor_at(mach, mach_grid, factor):
    """k(M), linear in the table, held at its ends."""
    n = mach_grid.shape[0]
    if mach <= mach_grid[0]:
        return factor[0]
    if mach >= mach_grid[n - 1]:
        return factor[n - 1]
    i = 0
    while mach_grid[i + 1] <= mach:
        i += 1
    w = (mach - mach_grid[i]) / (mach_grid[i + 1] - mach_grid[i])
    return factor[i] * (1.0 - w) + factor[i + 1] * w


@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def q_ratio_at(xi, rad, cd, mach, beta, x0, q_min, mach_grid, factor):
    """q_wake / q_inf at one point (the one kernel).

    Args:
        xi: axial distance behind the leading body's base, base diameters.
        rad: radial distance from the wake axis, base diameters.
        cd: the leading body's drag coefficient on its base area.
        mach: free-stream Mach number of the leading body.
        beta: mixing-length ratio l / b; x0: virtual origin, diameters;
            q_min: floor on the ratio, in [0, 1].
        mach_grid, factor: (K,) the half-width factor k(M) table.

    Returns:
        The ratio, in [q_min, 1]; 1 outside the wake and AHEAD_BLEND_DIAMETERS
        or more ahead of the base, continuous across the base plane.
    """
    if not xi > -AHEAD_BLEND_DIAMETERS or not cd > 0.0:
        return 1.0
    r = _behind_base(max(xi, 0.0), rad, cd, mach, beta, x0, q_min, mach_grid, factor)
    if xi < 0.0:
        # ahead of the base plane: the base's ratio, returning linearly to 1 over
        # AHEAD_BLEND_DIAMETERS, so that the ratio is continuous at the plane
        return 1.0 - (1.0 - r) * (1.0 + xi / AHEAD_BLEND_DIAMETERS)
    return r


@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _behind_base(xi, rad, cd, mach, beta, x0, q_min, mach_grid, factor):
    """The far-wake ratio at xi >= 0 base diameters behind the base (q_ratio_at's args)."""
    k = _factor_at(mach, mach_grid, factor)
    xe = xi + x0
    kk = (105.0 * beta * beta / (2.0 * np.pi)) ** (1.0 / 3.0)
    b = k * kk * (0.25 * np.pi * cd * xe) ** (1.0 / 3.0)  # half-width, diameters
    if not b > 0.0:  # at the origin itself (no virtual origin): a wake of no width
        return 1.0
    eta = rad / b
    if eta >= 1.0:
        return 1.0
    # centreline defect from the momentum integral: u1 = (35/18pi) C_D A / b^2
    d0 = (35.0 / 72.0) * cd / (b * b)
    s = 1.0 - eta * np.sqrt(eta)
    d = min(d0 * s * s, 1.0)
    return max((1.0 - d) * (1.0 - d), q_min)


@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def offset_at(px, py, pz, bx, by, bz, vx, vy, vz, diameter):
    """(axial, radial) of point p behind base point b, in diameters.

    The wake axis runs from b along -v, v the leading body's air-relative
    velocity (world frame, m/s); positions in m. (0, 0) with no airspeed.
    """
    sp = np.sqrt(vx * vx + vy * vy + vz * vz)
    if not sp > 0.0 or not diameter > 0.0:
        return 0.0, 0.0
    ex, ey, ez = -vx / sp, -vy / sp, -vz / sp
    dx, dy, dz = px - bx, py - by, pz - bz
    ax = dx * ex + dy * ey + dz * ez
    rx, ry, rz = dx - ax * ex, dy - ax * ey, dz - ax * ez
    return ax / diameter, np.sqrt(rx * rx + ry * ry + rz * rz) / diameter


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _ratio_kernel(xi, rad, cd, mach, beta, x0, q_min, mach_grid, factor, out):
    for n in range(xi.shape[0]):
        out[n] = q_ratio_at(
            xi[n], rad[n], cd[n], mach[n], beta[n], x0[n], q_min[n], mach_grid, factor
        )


def q_ratio(
    axial_diameters: np.ndarray,
    radial_diameters: np.ndarray,
    cd: np.ndarray | float,
    mach: np.ndarray | float,
    beta: np.ndarray | float = BETA_SCHLICHTING,
    virtual_origin_diameters: np.ndarray | float = 0.0,
    min_q_ratio: np.ndarray | float = 0.0,
    mach_grid: np.ndarray | None = None,
    spread_factor: np.ndarray | None = None,
) -> np.ndarray:
    """q_wake / q_inf at N points behind a leading body.

    Args:
        axial_diameters, radial_diameters: (N,) position behind the base along
            and off the wake axis, in base diameters.
        cd: drag coefficient of the leading body on its base area, scalar or (N,).
        mach: free-stream Mach number, scalar or (N,).
        beta, virtual_origin_diameters, min_q_ratio: the correlation's
            parameters (module docstring), scalar or (N,).
        mach_grid, spread_factor: (K,) the half-width factor against Mach
            (default: 1 at every Mach).

    Returns:
        (N,) ratio in [min_q_ratio, 1].
    """
    xi = np.ascontiguousarray(axial_diameters, dtype=float)
    n = xi.shape[0]

    def col(x):
        return np.ascontiguousarray(np.broadcast_to(np.asarray(x, dtype=float), (n,)))

    mg = np.array([0.0, 1.0]) if mach_grid is None else np.asarray(mach_grid, dtype=float)
    sf = np.ones(len(mg)) if spread_factor is None else np.asarray(spread_factor, dtype=float)
    out = np.empty(n)
    _ratio_kernel(
        xi, col(radial_diameters), col(cd), col(mach), col(beta),
        col(virtual_origin_diameters), col(min_q_ratio),
        np.ascontiguousarray(mg), np.ascontiguousarray(sf), out,
    )  # fmt: skip
    return out


def offsets(
    point_m: np.ndarray, base_m: np.ndarray, v_air_m_s: np.ndarray, diameter_m: np.ndarray | float
) -> tuple[np.ndarray, np.ndarray]:
    """(axial, radial) offsets of points behind a leading body, in its diameters.

    Args:
        point_m, base_m: (N, 3) the point and the leading body's base centre, m.
        v_air_m_s: (N, 3) the leading body's air-relative velocity, m/s.
        diameter_m: its base diameter, scalar or (N,), m.

    Returns:
        Two (N,) arrays; the axial one is negative ahead of the base.
    """
    d = np.broadcast_to(np.asarray(diameter_m, dtype=float), (len(point_m),))
    sp = np.linalg.norm(v_air_m_s, axis=1)
    e = -v_air_m_s / np.where(sp > 0, sp, 1.0)[:, None]
    r = point_m - base_m
    ax = np.einsum("ni,ni->n", r, e)
    rad = np.linalg.norm(r - ax[:, None] * e, axis=1)
    ok = (sp > 0) & (d > 0)
    safe = np.where(d > 0, d, 1.0)
    return np.where(ok, ax / safe, 0.0), np.where(ok, rad / safe, 0.0)
