"""The vehicle force pass compiled: every load of every body of N worlds in one loop.

The formulas are those of `sepmj.sim.nbody.forces` (its docstring), with the
physics modules' own one-point kernels (`atmosphere.state_at`,
`wind.velocity_at`, `gravity.accel_at`, `earth.accel_at`,
`aero.stage_loads_at`, and on the WGS-84 Earth `wgs84.gravity_j2_at` and
`wgs84.geodetic_alt_at`). Per-body tables of different sizes are padded into
one array each, with their sizes alongside. `pack` builds the arrays once per
run from the force pass's dataclasses.
"""

from __future__ import annotations

import numba
import numpy as np

from sepmj.physics import atmosphere, earth, gravity, thrust, wgs84, wind
from sepmj.physics.aero import stage_loads_at
from sepmj.physics.gravity import R_EARTH_M
from sepmj.physics.parachute import drag_area_at
from sepmj.sim.nbody.proximity import follower_ratio

# Per-body per-world parameters, columns of bprm (N, B, len(BODY_COLUMNS)).
BODY_COLUMNS = (
    "mass_kg", "area_m2", "length_m", "span_m", "chord_m", "moment_ref_m",
    "ca_scale", "cd", "clp", "cmq", "cnr", "cg_x_m", "cg_y_m", "cg_z_m",
)  # fmt: skip
# Per-body integers, columns of bint (B, len(BODY_INTS)).
BODY_INTS = ("id", "dof", "qvel_adr", "has_aero", "table", "n_mach", "n_alpha")


@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _add(xf, w, body, fx, fy, fz, px, py, pz, cx, cy, cz, mx, my, mz):
    """Add force (fx, fy, fz) at point p and moment m to body's CoM c, world w."""
    rx, ry, rz = px - cx, py - cy, pz - cz
    xf[w, body, 0] += fx
    xf[w, body, 1] += fy
    xf[w, body, 2] += fz
    xf[w, body, 3] += mx + ry * fz - rz * fy
    xf[w, body, 4] += my + rz * fx - rx * fz
    xf[w, body, 5] += mz + rx * fy - ry * fx


@numba.njit(cache=True, nogil=True, error_model="numpy")
def force_pass(
    t_s, dt_s, qvel, xpos, xipos, xmat, site_xpos, bint, bprm, t_mach, t_alpha, t_planes, t_damp,
    thr_int, thr_dir, thr_tab, thr_start, thr_scale, thr_level, h_int, h_axis, h_torque, h_on,
    env, const_t, const_rho, omega, wind_tab, xfrc, mach_out, q_out, tab_out, prox,
):  # fmt: skip
    """Every load of every body of every world into xfrc (N, nbody, 6), zeroed first.

    Args:
        t_s, dt_s: the window [t_s, t_s + dt_s] a thruster's force is the mean over, s
            (the step, or the kick's [t - dt/2, t + dt/2]: `sepmj.sim.nbody.midstep`).
            qvel (N, nv): the velocities the loads are read at; xpos, xipos
            (N, nbody, 3); xmat (N, nbody, 9); site_xpos (N, nsite, 3): the state.
        bint (B, 7), bprm (N, B, 14): the bodies (BODY_INTS, BODY_COLUMNS).
        t_mach (NT, M), t_alpha (NT, A) rad, t_planes (NT, 3, M, A), t_damp (NT, 3, M):
            the padded aerodynamic tables.
        thr_int (K, 3) body, site, table rows (0: the exponential law); thr_dir (K, 3);
            thr_tab (K, 2, L) time after start s and thrust N, or for the exponential
            law thr_tab[k, 0, :3] its tail-off start, time constant and cutoff, s after
            start; thr_start, thr_scale (N, K); thr_level (N, K) the exponential
            law's level, N (`sepmj.physics.thrust.thrust_at`). A thruster's force is its
            law's mean over the window [t_s, t_s + dt_s] (its exact impulse), so a
            burn's impulse does not depend on where its start or end falls in a step.
        h_int (H, 2) body and parent ids; h_axis (H, 3) body frame; h_torque (N, H) N m;
            h_on (N, H) engaged.
        env (6,): atmosphere, us76, wind, gravity, earth rotation, WGS-84 switches;
            const_t, const_rho: the constant atmosphere; omega (3,) rad/s; wind_tab (3, W).
            With WGS-84 the world frame is ECI: gravity is `wgs84.gravity_j2_at`, there
            are no apparent accelerations, the air moves with the Earth (v - OMEGA x r)
            and the altitude is the geodetic height (`wgs84.geodetic_alt_at`).
        mach_out, q_out: (N, B) each body's Mach number and dynamic pressure, written.
        tab_out: (N, B, 2) the Mach number and total incidence (rad) each body's
            table was looked up at, written (NaN: no table looked up;
            `sepmj.sim.nbody.tablecount`).
        prox: the wakes and covered faces (`sepmj.sim.nbody.proximity`): (order (B,)
            the bodies' order, every wake's leader before its follower; ca_f (N, B) the
            factor on each body's table C_A; w_int, w_prm, w_tab, w_on, w_cds the wakes;
            wake_out (N, B) each body's q_wake / q_inf, written). A follower's every
            aerodynamic load is at q_wake: its air density times the ratio.
    """
    n = qvel.shape[0]
    nb = bint.shape[0]
    order, ca_f, w_int, w_prm, w_tab, w_on, w_cds, wake_out = prox
    c6 = np.empty(6)
    fa = np.empty(3)
    ma = np.empty(3)
    r = np.empty((3, 3))
    lead_v = np.zeros((nb, 3))  # each body's air-relative velocity, Mach, C_D, base diameter
    lead_m = np.zeros(nb)
    lead_cd = np.zeros(nb)
    lead_d = np.zeros(nb)
    for w in range(n):
        for b in range(xfrc.shape[1]):
            for i in range(6):
                xfrc[w, b, i] = 0.0
        for kk in range(nb):
            k = order[kk]
            bid, dof, d = bint[k, 0], bint[k, 1], bint[k, 2]
            tab_out[w, k, 0] = tab_out[w, k, 1] = np.nan
            wake_out[w, k] = 1.0
            for i in range(3):
                for j in range(3):
                    r[i, j] = xmat[w, bid, 3 * i + j]
            cx, cy, cz = xipos[w, bid, 0], xipos[w, bid, 1], xipos[w, bid, 2]
            p = q = rr = 0.0
            if dof == 3:
                vx, vy, vz = qvel[w, d], qvel[w, d + 1], qvel[w, d + 2]
            else:
                p, q, rr = qvel[w, d + 3], qvel[w, d + 4], qvel[w, d + 5]
                ow0 = r[0, 0] * p + r[0, 1] * q + r[0, 2] * rr
                ow1 = r[1, 0] * p + r[1, 1] * q + r[1, 2] * rr
                ow2 = r[2, 0] * p + r[2, 1] * q + r[2, 2] * rr
                ox, oy, oz = cx - xpos[w, bid, 0], cy - xpos[w, bid, 1], cz - xpos[w, bid, 2]
                vx = qvel[w, d] + ow1 * oz - ow2 * oy
                vy = qvel[w, d + 1] + ow2 * ox - ow0 * oz
                vz = qvel[w, d + 2] + ow0 * oy - ow1 * ox
            m = bprm[w, k, 0]
            if env[5]:  # WGS-84 in ECI: J2 gravity, no apparent accelerations
                if env[3]:
                    gx, gy, gz = wgs84.gravity_j2_at(cx, cy, cz)
                    _add(
                        xfrc, w, bid, m * gx, m * gy, m * gz, cx, cy, cz, cx, cy, cz, 0.0, 0.0, 0.0
                    )
            else:
                if env[3]:
                    gx, gy, gz = gravity.accel_at(cx, cy, cz)
                    _add(
                        xfrc, w, bid, m * gx, m * gy, m * gz, cx, cy, cz, cx, cy, cz, 0.0, 0.0, 0.0
                    )
                if env[4]:
                    ax, ay, az = earth.accel_at(cx, cy, cz, vx, vy, vz, omega)
                    _add(
                        xfrc, w, bid, m * ax, m * ay, m * az, cx, cy, cz, cx, cy, cz, 0.0, 0.0, 0.0
                    )
            if not env[0]:
                continue
            if env[5]:
                alt = wgs84.geodetic_alt_at(cx, cy, cz)
                # still air turning with the Earth: v - OMEGA x r (the wind is off)
                vx, vy = vx + wgs84.OMEGA_RAD_S * cy, vy - wgs84.OMEGA_RAD_S * cx
            else:
                alt = np.sqrt(cx * cx + cy * cy + (cz + R_EARTH_M) ** 2) - R_EARTH_M
            if env[1]:
                _, _, rho, sound, _ = atmosphere.state_at(alt)
            else:
                rho = const_rho
                sound = np.sqrt(1.4 * 287.05287 * const_t)
            wx = wy = 0.0
            if env[2]:
                wx, wy = wind.velocity_at(alt, wind_tab)
            ux, uy, uz = vx - wx, vy - wy, vz
            speed = np.sqrt(ux * ux + uy * uy + uz * uz)
            qd = 0.5 * rho * speed * speed
            mach_out[w, k] = speed / sound
            q_out[w, k] = qd
            area, length = bprm[w, k, 1], bprm[w, k, 2]
            lead_v[k, 0], lead_v[k, 1], lead_v[k, 2] = ux, uy, uz
            lead_m[k], lead_cd[k], lead_d[k] = (
                speed / sound,
                bprm[w, k, 7],
                np.sqrt(4.0 * area / np.pi),
            )
            if w_int.shape[0]:
                wake_out[w, k] = follower_ratio(
                    w, k, site_xpos, w_int, w_prm, w_tab, w_on, w_cds, lead_v, lead_m, lead_cd,
                    lead_d,
                )  # fmt: skip
            if not bint[k, 3]:
                continue
            qs = qd * area
            if wake_out[w, k] != 1.0:  # in a wake: every aerodynamic load at q_wake
                qs *= wake_out[w, k]
                rho *= wake_out[w, k]
            tb = bint[k, 4]
            if tb >= 0:
                nm, na = bint[k, 5], bint[k, 6]
                m_t, _, a_t, _, c_a = stage_loads_at(
                    t_mach[tb, :nm], t_alpha[tb, :na], t_planes[tb, :, :nm, :na],
                    t_damp[tb, :, :nm], r, ux, uy, uz, p, q, rr, rho, sound, area, length,
                    bprm[w, k, 6] * ca_f[w, k], c6, fa, ma,
                )  # fmt: skip
                lead_cd[k] += c_a
                tab_out[w, k, 0], tab_out[w, k, 1] = m_t, a_t
                # the moment reference, station s on the axis: body-frame point
                # (x_cg - s, -y_cg, -z_cg) (the body frame's origin is the CG)
                lx = bprm[w, k, 11] - bprm[w, k, 5]
                ly, lz = -bprm[w, k, 12], -bprm[w, k, 13]
                px = xpos[w, bid, 0] + r[0, 0] * lx + r[0, 1] * ly + r[0, 2] * lz
                py = xpos[w, bid, 1] + r[1, 0] * lx + r[1, 1] * ly + r[1, 2] * lz
                pz = xpos[w, bid, 2] + r[2, 0] * lx + r[2, 1] * ly + r[2, 2] * lz
                _add(xfrc, w, bid, fa[0], fa[1], fa[2], px, py, pz, cx, cy, cz, ma[0], ma[1], ma[2])
            if speed > 0:
                f = -qs * bprm[w, k, 7] / speed
                _add(xfrc, w, bid, f * ux, f * uy, f * uz, cx, cy, cz, cx, cy, cz, 0.0, 0.0, 0.0)
                if dof == 6:
                    span, chord = bprm[w, k, 3], bprm[w, k, 4]
                    h = qs * 0.5 / speed
                    mb0 = h * span * span * bprm[w, k, 8] * p
                    mb1 = h * chord * chord * bprm[w, k, 9] * q
                    mb2 = h * span * span * bprm[w, k, 10] * rr
                    mx = r[0, 0] * mb0 + r[0, 1] * mb1 + r[0, 2] * mb2
                    my = r[1, 0] * mb0 + r[1, 1] * mb1 + r[1, 2] * mb2
                    mz = r[2, 0] * mb0 + r[2, 1] * mb1 + r[2, 2] * mb2
                    _add(xfrc, w, bid, 0.0, 0.0, 0.0, cx, cy, cz, cx, cy, cz, mx, my, mz)
        for k in range(thr_int.shape[0]):
            bid, site, nt = thr_int[k, 0], thr_int[k, 1], thr_int[k, 2]
            tau = t_s - thr_start[w, k]
            if nt == 0:  # the exponential law
                if tau + dt_s <= 0.0 or tau >= thr_tab[k, 0, 2]:
                    continue
                lv, t_off, tc = thr_level[w, k], thr_tab[k, 0, 0], thr_tab[k, 0, 1]
                cut = thr_tab[k, 0, 2]
                imp = thrust.impulse_at(tau + dt_s, lv, t_off, tc, cut) - thrust.impulse_at(
                    tau, lv, t_off, tc, cut
                )
            else:
                if tau + dt_s <= thr_tab[k, 0, 0] or tau >= thr_tab[k, 0, nt - 1]:
                    continue
                imp = thrust.table_impulse_at(
                    tau + dt_s, thr_tab[k, 0], thr_tab[k, 1], nt
                ) - thrust.table_impulse_at(tau, thr_tab[k, 0], thr_tab[k, 1], nt)
            f = imp / dt_s * thr_scale[w, k]
            dx, dy, dz = thr_dir[k, 0], thr_dir[k, 1], thr_dir[k, 2]
            fx = f * (xmat[w, bid, 0] * dx + xmat[w, bid, 1] * dy + xmat[w, bid, 2] * dz)
            fy = f * (xmat[w, bid, 3] * dx + xmat[w, bid, 4] * dy + xmat[w, bid, 5] * dz)
            fz = f * (xmat[w, bid, 6] * dx + xmat[w, bid, 7] * dy + xmat[w, bid, 8] * dz)
            _add(
                xfrc, w, bid, fx, fy, fz, site_xpos[w, site, 0], site_xpos[w, site, 1],
                site_xpos[w, site, 2], xipos[w, bid, 0], xipos[w, bid, 1], xipos[w, bid, 2],
                0.0, 0.0, 0.0,
            )  # fmt: skip
        for k in range(h_int.shape[0]):
            if not h_on[w, k]:
                continue
            bid, par = h_int[k, 0], h_int[k, 1]
            tq = h_torque[w, k]
            a0, a1, a2 = h_axis[k, 0], h_axis[k, 1], h_axis[k, 2]
            mx = tq * (xmat[w, bid, 0] * a0 + xmat[w, bid, 1] * a1 + xmat[w, bid, 2] * a2)
            my = tq * (xmat[w, bid, 3] * a0 + xmat[w, bid, 4] * a1 + xmat[w, bid, 5] * a2)
            mz = tq * (xmat[w, bid, 6] * a0 + xmat[w, bid, 7] * a1 + xmat[w, bid, 8] * a2)
            xfrc[w, bid, 3] += mx
            xfrc[w, bid, 4] += my
            xfrc[w, bid, 5] += mz
            xfrc[w, par, 3] -= mx
            xfrc[w, par, 4] -= my
            xfrc[w, par, 5] -= mz


@numba.njit(cache=True, nogil=True, error_model="numpy")
def hinge_angles(xquat, h_int, h_rel0, h_axis, out):
    """Each hinge's turn about its axis since the start, deg, into out (N, H).

    The relative turn q = conj(rel0) * conj(q_parent) * q_body (rel0 the
    parent-to-body turn at the start) is about the hinge axis (body frame);
    its angle there is 2 atan2(v . axis, w).
    """
    for w in range(xquat.shape[0]):
        for k in range(h_int.shape[0]):
            qb = xquat[w, h_int[k, 0]]
            qp = xquat[w, h_int[k, 1]]
            # a = conj(qp) * qb
            aw = qp[0] * qb[0] + qp[1] * qb[1] + qp[2] * qb[2] + qp[3] * qb[3]
            ax = qp[0] * qb[1] - qp[1] * qb[0] - qp[2] * qb[3] + qp[3] * qb[2]
            ay = qp[0] * qb[2] + qp[1] * qb[3] - qp[2] * qb[0] - qp[3] * qb[1]
            az = qp[0] * qb[3] - qp[1] * qb[2] + qp[2] * qb[1] - qp[3] * qb[0]
            r = h_rel0[k]
            # q = conj(r) * a
            qw = r[0] * aw + r[1] * ax + r[2] * ay + r[3] * az
            qx = r[0] * ax - r[1] * aw - r[2] * az + r[3] * ay
            qy = r[0] * ay + r[1] * az - r[2] * aw - r[3] * ax
            qz = r[0] * az - r[1] * ay + r[2] * ax - r[3] * aw
            s = qx * h_axis[k, 0] + qy * h_axis[k, 1] + qz * h_axis[k, 2]
            if qw < 0:
                qw, s = -qw, -s
            out[w, k] = np.degrees(2.0 * np.arctan2(s, qw))


def pad_tables(tables: list) -> tuple[np.ndarray, ...]:
    """AeroTables -> padded (t_mach, t_alpha, t_planes, t_damp); one dummy if none."""
    if not tables:
        return np.zeros((1, 2)), np.zeros((1, 2)), np.zeros((1, 3, 2, 2)), np.zeros((1, 3, 2))
    mm = max(len(t.mach) for t in tables)
    ma = max(len(t.alpha_rad) for t in tables)
    tm, tal = np.zeros((len(tables), mm)), np.zeros((len(tables), ma))
    tp, td = np.zeros((len(tables), 3, mm, ma)), np.zeros((len(tables), 3, mm))
    for i, t in enumerate(tables):
        nm, na = len(t.mach), len(t.alpha_rad)
        tm[i, :nm], tal[i, :na] = t.mach, t.alpha_rad
        tp[i, :, :nm, :na], td[i, :, :nm] = t.planes, t.damping
    return tm, tal, tp, td


# Per-parachute per-world parameters, columns of c_prm (N, C, len(CHUTE_COLUMNS)).
CHUTE_COLUMNS = (
    "bag_cd_s_m2", "reefed_cd_s_m2", "full_cd_s_m2", "reefed_fill_time_s", "full_fill_time_s",
    "fill_exponent", "cd_s_scale", "disreef_time_s", "riser_length_m", "riser_damping_n_s_m",
)  # fmt: skip
# Per-parachute integers, columns of c_int (C, len(CHUTE_INTS)).
CHUTE_INTS = (
    "body", "qvel_adr", "carrier", "attach_site", "riser_tendon", "carrier_qvel_adr",
    "carrier_dof",
)  # fmt: skip


@numba.njit(cache=True, nogil=True, error_model="numpy")
def parachute_pass(
    t_s, qvel, xpos, xipos, xmat, site_xpos, ten_length, c_int, c_prm, ejected, t_ls,
    env, const_t, const_rho, wind_tab, xfrc, cds_out, q_ratio,
):  # fmt: skip
    """Each ejected parachute's drag and its riser's damping, added to xfrc.

    Drag -q S C_D(t) along the canopy's air-relative velocity, with S C_D from
    `parachute.drag_area_at` (bag before line stretch, reefed, then full from
    disreef); the riser's damping c dL/dt along the riser while it is taut
    (dead-banded like the riser spring), on the canopy and, at the attachment,
    on the carrier. dL/dt is the riser's stretch rate at qvel, (site - canopy)
    . (v_site - v_canopy) / L, so that it is read at the same velocities as the
    drag (`sepmj.sim.nbody.midstep`). Args as `force_pass` (qvel: the velocities
    the loads are read at), plus ten_length (N, ntendon) m, c_int (C, 7) and
    c_prm (N, C, 10) (CHUTE_INTS, CHUTE_COLUMNS), ejected (N, C) bool, t_ls (N, C)
    line-stretch times (inf before), cds_out (N, C) m^2, written, and q_ratio
    (N, C) the q_wake / q_inf each canopy flies at (`force_pass`'s wake_out), on
    its drag.
    """
    for w in range(qvel.shape[0]):
        for k in range(c_int.shape[0]):
            cds_out[w, k] = 0.0
            if not ejected[w, k]:
                continue
            bid, d, car, site, ten = c_int[k, 0], c_int[k, 1], c_int[k, 2], c_int[k, 3], c_int[k, 4]
            p = c_prm[w, k]
            cds, _ = drag_area_at(
                t_s, True, t_ls[w, k], p[7], p[0], p[1], p[2], p[3], p[4], p[5], p[6]
            )
            cds_out[w, k] = cds
            cx, cy, cz = xipos[w, bid, 0], xipos[w, bid, 1], xipos[w, bid, 2]
            if env[0]:
                alt = np.sqrt(cx * cx + cy * cy + (cz + R_EARTH_M) ** 2) - R_EARTH_M
                if env[1]:
                    _, _, rho, _, _ = atmosphere.state_at(alt)
                else:
                    rho = const_rho
                wx = wy = 0.0
                if env[2]:
                    wx, wy = wind.velocity_at(alt, wind_tab)
                ux, uy, uz = qvel[w, d] - wx, qvel[w, d + 1] - wy, qvel[w, d + 2]
                speed = np.sqrt(ux * ux + uy * uy + uz * uz)
                f = -0.5 * rho * speed * cds
                if q_ratio[w, k] != 1.0:
                    f *= q_ratio[w, k]
                xfrc[w, bid, 0] += f * ux
                xfrc[w, bid, 1] += f * uy
                xfrc[w, bid, 2] += f * uz
            length = ten_length[w, ten]
            if length > p[8]:
                ex = site_xpos[w, site, 0] - cx
                ey = site_xpos[w, site, 1] - cy
                ez = site_xpos[w, site, 2] - cz
                n = np.sqrt(ex * ex + ey * ey + ez * ez)
                if n > 0:
                    # the attachment site's velocity on the carrier
                    ca, cdof = c_int[k, 5], c_int[k, 6]
                    sx, sy, sz = qvel[w, ca], qvel[w, ca + 1], qvel[w, ca + 2]
                    if cdof == 6:
                        p0, p1, p2 = qvel[w, ca + 3], qvel[w, ca + 4], qvel[w, ca + 5]
                        m9 = xmat[w, car]
                        o0 = m9[0] * p0 + m9[1] * p1 + m9[2] * p2
                        o1 = m9[3] * p0 + m9[4] * p1 + m9[5] * p2
                        o2 = m9[6] * p0 + m9[7] * p1 + m9[8] * p2
                        rx = site_xpos[w, site, 0] - xpos[w, car, 0]
                        ry = site_xpos[w, site, 1] - xpos[w, car, 1]
                        rz = site_xpos[w, site, 2] - xpos[w, car, 2]
                        sx += o1 * rz - o2 * ry
                        sy += o2 * rx - o0 * rz
                        sz += o0 * ry - o1 * rx
                    rate = (  # dL/dt, m/s
                        ex * (sx - qvel[w, d])
                        + ey * (sy - qvel[w, d + 1])
                        + ez * (sz - qvel[w, d + 2])
                    ) / n
                    g = p[9] * rate / n  # pulls the ends together as it stretches
                    _add(
                        xfrc, w, bid, g * ex, g * ey, g * ez, cx, cy, cz, cx, cy, cz, 0.0, 0.0, 0.0
                    )
                    _add(
                        xfrc, w, car, -g * ex, -g * ey, -g * ez, site_xpos[w, site, 0],
                        site_xpos[w, site, 1], site_xpos[w, site, 2], xipos[w, car, 0],
                        xipos[w, car, 1], xipos[w, car, 2], 0.0, 0.0, 0.0,
                    )  # fmt: skip
