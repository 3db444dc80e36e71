"""The engine's force pass: every load of every world in one compiled loop.

Per world, from the closed-form kinematics and the mid-step velocities it
evaluates, in this order and with the force modules' own kernels:

* the CoM velocities of the three bodies;
* the atmosphere (`atmosphere.state_at` or the constant one) and the wind
  (`wind.velocity_at`) at each body's altitude above the spherical Earth;
* gravity (`gravity.accel_at`) and the Earth-rotation apparent accelerations
  (`earth.accel_at`) on each body's mass;
* both stages' aerodynamic loads (`aero.stage_loads_at`), the booster's and
  the parachute's scaled by the dynamic-pressure ratio of the wakes they fly in
  (`wake.q_ratio_at`; with the wake off the ratio is exactly 1);
* the residual thrust at the nozzle (`thrust.thrust_at`);
* the parachute's drag (`parachute.drag_area_at`) and the riser's damping,
  dead-banded like the riser spring;

and writes them, moved to each body's CoM as `mj_applyFT` does, into an
(N, nbody, 6) `xfrc_applied`. At a few thousand worlds the same formulas as
separate numpy passes cost a third of MuJoCo's step; fused, a few percent.

The numbers each world needs are packed once per run by `pack_params` into an
(N, len(PARAM_COLUMNS)) array; diagnostics come back in an (N, len(OUT_COLUMNS))
array, both with named columns.
"""

from __future__ import annotations

import numba
import numpy as np

from sepmj.physics import aero, atmosphere, earth, gravity, parachute, thrust, wake, wind
from sepmj.physics.forces import add_point as _add
from sepmj.physics.gravity import R_EARTH_M
from sepmj.sim.forcelayout import (  # noqa: F401  (the layout, re-exported)
    ENV_NAMES,
    IDX_NAMES,
    OUT,
    OUT_COLUMNS,
    PARAM,
    PARAM_COLUMNS,
    WAKE_NAMES,
    Environment,
    pack_params,
)


@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _point_velocity(vx, vy, vz, ow0, ow1, ow2, px, py, pz, ox, oy, oz):
    """Velocity of a point of a rigid body: v_origin + omega_world x (point - origin)."""
    r0, r1, r2 = px - ox, py - oy, pz - oz
    return vx + (ow1 * r2 - ow2 * r1), vy + (ow2 * r0 - ow0 * r2), vz + (ow0 * r1 - ow1 * r0)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _kernel(
    t_s,
    qv,
    xpos,
    xmat,
    xipos,
    site,
    ten,
    released,
    ejected,
    t_ls,
    prm,
    idx,
    env,
    const_t,
    const_rho,
    omega,
    wind_tab,
    wake_sw,
    wake_tab,
    tb,
    tp,
    xfrc,
    out,
):
    # The loop body indexes arrays element by element and works in scratch
    # arrays made once: a slice or reshape per world would make a new array
    # view, with an atomic reference count, several times per world.
    ib, ip, ic = idx[0], idx[1], idx[2]
    db, dp, dc = idx[3], idx[4], idx[5]
    s_ab, s_ap, s_noz, s_att, s_apex, t_riser = idx[6], idx[7], idx[8], idx[9], idx[10], idx[11]
    s_stow = idx[12]
    nb = xfrc.shape[1]
    c = np.empty(6)
    fa = np.empty(3)
    ma = np.empty(3)
    com_b = np.empty(3)
    com_p = np.empty(3)
    pt = np.empty((3, 3))
    vel = np.empty((3, 3))
    vair = np.empty((3, 3))
    rho = np.empty(3)
    snd = np.empty(3)
    owb = np.empty(3)
    owp = np.empty(3)
    rb = np.empty((3, 3))
    rp = np.empty((3, 3))
    xf = np.empty((nb, 6))
    bodies = (ib, ip, ic)
    for w in range(qv.shape[0]):
        for i in range(3):
            for j in range(3):
                rb[i, j] = xmat[w, ib, 3 * i + j]
                rp[i, j] = xmat[w, ip, 3 * i + j]
        # Before bag ejection the payload body is the whole stage (CoM at its
        # origin) and the parachute rides at the stowage point; the three mass
        # points (pt) are still booster, payload structure and parachute, each
        # loaded where it is, and com is each MuJoCo body's CoM, where
        # xfrc_applied acts.
        stowed = not ejected[w]
        mc_ms = prm[w, 2] / prm[w, 1]
        omb0, omb1, omb2 = qv[w, db + 3], qv[w, db + 4], qv[w, db + 5]
        omp0, omp1, omp2 = qv[w, dp + 3], qv[w, dp + 4], qv[w, dp + 5]
        for k in range(3):
            owb[k] = rb[k, 0] * omb0 + rb[k, 1] * omb1 + rb[k, 2] * omb2
            owp[k] = rp[k, 0] * omp0 + rp[k, 1] * omp1 + rp[k, 2] * omp2
            com_b[k] = xipos[w, ib, k]
            com_p[k] = xipos[w, ip, k]
            pt[0, k] = com_b[k]
            if stowed:
                # structure CoM: the stage CG less the parachute's share
                pt[1, k] = xpos[w, ip, k] - mc_ms * (site[w, s_stow, k] - xpos[w, ip, k])
                pt[2, k] = site[w, s_stow, k]
            else:
                pt[1, k] = com_p[k]
                pt[2, k] = xipos[w, ic, k]
        # mass-point velocities: v_origin + (R omega_body) x (point - origin)
        vel[0, 0], vel[0, 1], vel[0, 2] = _point_velocity(
            qv[w, db], qv[w, db + 1], qv[w, db + 2], owb[0], owb[1], owb[2],
            pt[0, 0], pt[0, 1], pt[0, 2], xpos[w, ib, 0], xpos[w, ib, 1], xpos[w, ib, 2],
        )  # fmt: skip
        for j in range(1, 3):
            if j == 2 and not stowed:
                for k in range(3):
                    vel[2, k] = qv[w, dc + k]
            else:
                vel[j, 0], vel[j, 1], vel[j, 2] = _point_velocity(
                    qv[w, dp], qv[w, dp + 1], qv[w, dp + 2], owp[0], owp[1], owp[2],
                    pt[j, 0], pt[j, 1], pt[j, 2], xpos[w, ip, 0], xpos[w, ip, 1], xpos[w, ip, 2],
                )  # fmt: skip
        # environment of each body
        xf[:] = 0.0
        masses = (prm[w, 0], prm[w, 1], prm[w, 2])
        for j in range(3):
            x, y, z = pt[j, 0], pt[j, 1], pt[j, 2]
            zc = z + R_EARTH_M
            alt = np.sqrt(x * x + y * y + zc * zc) - R_EARTH_M
            out[w, 24 + j] = alt  # alt_*_m: the altitude the environment is read at
            if env[1]:
                _, _, rh, a, _ = atmosphere.state_at(alt)
            else:
                rh = const_rho
                _, a, _ = atmosphere.gas_state(const_t, const_rho * atmosphere._R_AIR * const_t)
            rho[j] = rh if env[0] else 0.0
            snd[j] = a
            wx, wy = wind.velocity_at(alt, wind_tab) if env[2] else (0.0, 0.0)
            vair[j, 0] = vel[j, 0] - wx
            vair[j, 1] = vel[j, 1] - wy
            vair[j, 2] = vel[j, 2]
            ax = ay = az = 0.0
            if env[3]:
                gx, gy, gz = gravity.accel_at(x, y, z)
                ax, ay, az = ax + gx, ay + gy, az + gz
            if env[4]:
                ex, ey, ez = earth.accel_at(x, y, z, vel[j, 0], vel[j, 1], vel[j, 2], omega)
                ax, ay, az = ax + ex, ay + ey, az + ez
            m = masses[j]
            if stowed and j > 0:  # carried by the payload body, at its point
                _add(xf, ip, m * ax, m * ay, m * az, x, y, z, com_p)
            else:
                b = bodies[j]
                xf[b, 0] += m * ax
                xf[b, 1] += m * ay
                xf[b, 2] += m * az
        # aerodynamics, at each stage's moment reference point: the payload
        # first, whose drag makes the wake the booster flies in (each body's
        # own loads are summed in the same order either way)
        mach_p, q_p, al_p, ax_p, ca_p = aero.stage_loads_at(
            tp[0], tp[1], tp[2], tp[3], rp, vair[1, 0], vair[1, 1], vair[1, 2],
            omp0, omp1, omp2, rho[1], snd[1], prm[w, 7], prm[w, 8], prm[w, 9], c, fa, ma,
        )  # fmt: skip
        sx, sy, sz = site[w, s_ap, 0], site[w, s_ap, 1], site[w, s_ap, 2]
        _add(xf, ip, fa[0], fa[1], fa[2], sx, sy, sz, com_p)
        for k in range(3):
            xf[ip, 3 + k] += ma[k]
        cds, phase = parachute.drag_area_at(
            t_s, ejected[w], t_ls[w], prm[w, 21], prm[w, 14], prm[w, 15], prm[w, 16],
            prm[w, 17], prm[w, 18], prm[w, 19], prm[w, 20],
        )  # fmt: skip
        # the wakes: the payload's from its base (the riser attachment), of
        # diameter sqrt(4 S / pi) and C_D its C_A; the canopy's from its point
        # mass, of diameter D0 from S C_D, whose C_D on its own area is C_D0
        sb0, sb1, sb2 = site[w, s_ab, 0], site[w, s_ab, 1], site[w, s_ab, 2]
        at0, at1, at2 = site[w, s_att, 0], site[w, s_att, 1], site[w, s_att, 2]
        rw_b = 1.0
        rw_c = 1.0
        if wake_sw[0]:
            d_p = np.sqrt(4.0 * prm[w, 7] / np.pi)
            if wake_sw[1] and released[w]:
                xi, rr_ = wake.offset_at(
                    sb0, sb1, sb2, at0, at1, at2, vair[1, 0], vair[1, 1], vair[1, 2], d_p,
                )  # fmt: skip
                rw_b *= wake.q_ratio_at(
                    xi, rr_, ca_p, mach_p, prm[w, 25], prm[w, 26], prm[w, 27], wake_tab[0],
                    wake_tab[1],
                )  # fmt: skip
            if wake_sw[2] and t_s >= t_ls[w] and cds > 0.0:
                d_c = np.sqrt(4.0 * cds / (wake.CANOPY_CD0 * np.pi))
                mach_c = np.sqrt(vair[2, 0] ** 2 + vair[2, 1] ** 2 + vair[2, 2] ** 2) / snd[2]
                xi, rr_ = wake.offset_at(
                    sb0, sb1, sb2, pt[2, 0], pt[2, 1], pt[2, 2],
                    vair[2, 0], vair[2, 1], vair[2, 2], d_c,
                )  # fmt: skip
                rw_b *= wake.q_ratio_at(
                    xi, rr_, wake.CANOPY_CD0, mach_c, prm[w, 25], prm[w, 26], prm[w, 27],
                    wake_tab[0], wake_tab[1],
                )  # fmt: skip
            if wake_sw[3] and ejected[w]:
                xi, rr_ = wake.offset_at(
                    pt[2, 0], pt[2, 1], pt[2, 2], at0, at1, at2,
                    vair[1, 0], vair[1, 1], vair[1, 2], d_p,
                )  # fmt: skip
                rw_c = wake.q_ratio_at(
                    xi, rr_, ca_p, mach_p, prm[w, 25], prm[w, 26], prm[w, 27], wake_tab[0],
                    wake_tab[1],
                )  # fmt: skip
        ca_b = prm[w, 5] * (1.0 if released[w] else prm[w, 6])
        mach_b, q_b, al_b, ax_b, _ = aero.stage_loads_at(
            tb[0], tb[1], tb[2], tb[3], rb, vair[0, 0], vair[0, 1], vair[0, 2],
            omb0, omb1, omb2, rho[0], snd[0], prm[w, 3], prm[w, 4], ca_b, c, fa, ma,
        )  # fmt: skip
        if rw_b != 1.0:
            ax_b *= rw_b
            for k in range(3):
                fa[k] *= rw_b
                ma[k] *= rw_b
        _add(xf, ib, fa[0], fa[1], fa[2], sb0, sb1, sb2, com_b)
        for k in range(3):
            xf[ib, 3 + k] += ma[k]
        # residual thrust along the booster axis, at the nozzle
        th = thrust.thrust_at(t_s, prm[w, 10], prm[w, 11], prm[w, 12], prm[w, 13])
        _add(
            xf, ib, th * rb[0, 0], th * rb[1, 0], th * rb[2, 0],
            site[w, s_noz, 0], site[w, s_noz, 1], site[w, s_noz, 2], com_b,
        )  # fmt: skip
        # parachute drag, through the canopy's point mass
        v0, v1, v2 = vair[2, 0], vair[2, 1], vair[2, 2]
        spd = np.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
        s_ = 0.5 * rho[2] * spd * spd * cds / (spd if spd > 0 else 1.0)
        if rw_c != 1.0:
            s_ *= rw_c
        fc0, fc1, fc2 = -s_ * v0, -s_ * v1, -s_ * v2
        # riser damping on the riser's rate, dead-banded like the riser spring
        # (MuJoCo's tendon damping is not)
        length = ten[w, t_riser]
        u0 = site[w, s_apex, 0] - at0
        u1 = site[w, s_apex, 1] - at1
        u2 = site[w, s_apex, 2] - at2
        un = max(np.sqrt(u0 * u0 + u1 * u1 + u2 * u2), 1e-12)
        u0, u1, u2 = u0 / un, u1 / un, u2 / un
        a0, a1, a2 = at0 - pt[1, 0], at1 - pt[1, 1], at2 - pt[1, 2]
        va0 = vel[1, 0] + (owp[1] * a2 - owp[2] * a1)
        va1 = vel[1, 1] + (owp[2] * a0 - owp[0] * a2)
        va2 = vel[1, 2] + (owp[0] * a1 - owp[1] * a0)
        rate = u0 * (vel[2, 0] - va0) + u1 * (vel[2, 1] - va1) + u2 * (vel[2, 2] - va2)
        if length > prm[w, 24]:
            fd = max(prm[w, 22] * rate, -prm[w, 23] * (length - prm[w, 24]))
        else:
            fd = 0.0
        xf[ic, 0] += fc0 - fd * u0
        xf[ic, 1] += fc1 - fd * u1
        xf[ic, 2] += fc2 - fd * u2
        _add(xf, ip, fd * u0, fd * u1, fd * u2, at0, at1, at2, com_p)
        for b in range(nb):
            for k in range(6):
                xfrc[w, b, k] = xf[b, k]
        # diagnostics
        for k in range(3):
            out[w, k] = vel[0, k]
            out[w, 3 + k] = vel[1, k]
            out[w, 6 + k] = vel[2, k]
        out[w, 9], out[w, 10], out[w, 11], out[w, 12] = mach_b, mach_p, q_b, q_p
        out[w, 13], out[w, 14], out[w, 15], out[w, 16] = al_b, al_p, ax_b, ax_p
        out[w, 17] = th
        out[w, 18] = np.sqrt(fc0 * fc0 + fc1 * fc1 + fc2 * fc2)
        out[w, 19], out[w, 20], out[w, 21] = cds, phase, fd
        out[w, 22], out[w, 23] = rw_b, rw_c
        # the canopy's free-stream Mach and q (its drag above also has the wake's
        # ratio), and each stage's body rates (MuJoCo's free-joint angular
        # velocity is in body axes), rad/s
        out[w, 27], out[w, 28] = spd / snd[2], 0.5 * rho[2] * spd * spd
        out[w, 29], out[w, 30], out[w, 31] = omb0, omb1, omb2
        out[w, 32], out[w, 33], out[w, 34] = omp0, omp1, omp2
        # the payload frame's origin (the stage CG, as the trace's position): a
        # free joint's linear velocity
        out[w, 35], out[w, 36], out[w, 37] = qv[w, dp], qv[w, dp + 1], qv[w, dp + 2]


def loads(
    t_s: float,
    qv: np.ndarray,
    kin,
    released: np.ndarray,
    ejected: np.ndarray,
    t_line_stretch_s: np.ndarray,
    params: np.ndarray,
    idx: np.ndarray,
    environment: Environment,
    table_booster: aero.AeroTable,
    table_payload: aero.AeroTable,
    xfrc: np.ndarray,
    out: np.ndarray,
) -> None:
    """Every world's loads into xfrc, diagnostics into out.

    Args:
        t_s: simulation time, s.
        qv: (N, nv) velocities at t (m/s, rad/s; angular in body axes).
        kin: `kinematics.Kinematics` at t.
        released, ejected: (N,) bool, clamp released, bag ejected.
        t_line_stretch_s: (N,) s, inf before line stretch.
        params: (N, len(PARAM_COLUMNS)) from `pack_params`.
        idx: (len(IDX_NAMES),) int64 body, dof, site and tendon ids.
        environment: the environment's switches and tables.
        table_booster, table_payload: the stages' aerodynamic tables.
        xfrc: (N, nbody, 6) output, N and N m at each body's CoM, world frame.
        out: (N, len(OUT_COLUMNS)) output diagnostics.
    """
    e = environment

    def tab(t: aero.AeroTable):
        return (t.mach, t.alpha_rad, t.planes, t.damping)

    _kernel(
        float(t_s),
        np.ascontiguousarray(qv),
        kin.xpos,
        kin.xmat,
        kin.xipos,
        kin.site_xpos,
        kin.ten_length,
        np.ascontiguousarray(released, dtype=np.bool_),
        np.ascontiguousarray(ejected, dtype=np.bool_),
        np.ascontiguousarray(t_line_stretch_s, dtype=float),
        params,
        idx,
        e.switches,
        e.const_t_k,
        e.const_rho_kg_m3,
        e.omega_rad_s,
        e.wind_tab,
        e.wake,
        e.wake_tab,
        tab(table_booster),
        tab(table_payload),
        xfrc,
        out,
    )
