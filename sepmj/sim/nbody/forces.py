"""The vehicle engine's force pass: every load on every body of N worlds.

Per body, from MuJoCo's state and the velocities the engine reads the loads at
(the step's time: `sepmj.sim.nbody.midstep`), into (N, nbody, 6)
`xfrc_applied` at the body's CoM (moments moved as `mj_applyFT` does):

* gravity of the spherical Earth (`gravity.gravity_accel`) and the Earth-rotation
  apparent accelerations (`earth.apparent_accel`) on its mass; on the WGS-84
  Earth (`Env.wgs84`, world frame ECI) J2 gravity (`wgs84.gravity_j2`) alone,
  with the air turning with the Earth (`wgs84.air_velocity_eci`) and the
  geodetic altitude;
* its aerodynamics: the coefficient tables (`aero.aero_loads`, at the moment
  reference station), a constant drag coefficient along the air-relative
  velocity, constant damping derivatives;
* thrusters at their sites, along their body axes, from thrust-time tables or
  the exponential law: each step gets the law's mean over its window (its
  exact impulse; the engine's kick window, `midstep.Kicks.thrust_window`), so
  a burn's impulse does not depend on where it starts or ends in a step;
* hinge torques about the hinge axis while the hinge is engaged, with their
  reaction on the parent;
* the wakes and covered faces (`sepmj.sim.nbody.proximity`): a follower's
  aerodynamic loads at q_wake (`wake.q_ratio` at its site, behind its leader's,
  leaders loaded first), a covered body's table C_A times its weld's factor.

The same formulas serve one world or thousands; the numbers are numpy passes
over the worlds, one body at a time (the paper case's fused kernel,
`sepmj.sim.stepforces`, is specialised to its three bodies).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sepmj.physics import atmosphere, earth, gravity, wake, wgs84, wind
from sepmj.physics.aero import AeroTable, aero_loads
from sepmj.physics.gravity import R_EARTH_M


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross product of (N, 3) arrays."""
    return np.stack(
        [
            a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1],
            a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2],
            a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0],
        ],
        axis=1,
    )


def matvec(r: np.ndarray, v: np.ndarray) -> np.ndarray:
    """(N, 3, 3) @ (N, 3) or (3,) -> (N, 3)."""
    return np.einsum("nij,...j->ni", r, v) if v.ndim == 1 else np.einsum("nij,nj->ni", r, v)


@dataclass(frozen=True)
class BodyLoads:
    """What the force pass needs of one body.

    Attributes:
        name, id, dof, qvel_adr: its name, model body id, 6 or 3, qvel address.
        mass_kg: (N,) per world.
        table: its coefficient tables, or None.
        area_m2, length_m, span_m, chord_m, moment_ref_m: (N,) reference values.
        cg_x_m, cg_y_m, cg_z_m: (N,) the CG station and offsets (the body
            frame's origin is the CG, so the forward end is at (x_cg, -y_cg, -z_cg)).
        ca_scale, cd, clp, cmq, cnr: (N,) scale and constant coefficients.
        has_aero: whether any aerodynamic load acts on it.
    """

    name: str
    id: int
    dof: int
    qvel_adr: int
    mass_kg: np.ndarray
    table: AeroTable | None
    area_m2: np.ndarray
    length_m: np.ndarray
    span_m: np.ndarray
    chord_m: np.ndarray
    moment_ref_m: np.ndarray
    cg_x_m: np.ndarray
    cg_y_m: np.ndarray
    cg_z_m: np.ndarray
    ca_scale: np.ndarray
    cd: np.ndarray
    clp: np.ndarray
    cmq: np.ndarray
    cnr: np.ndarray
    has_aero: bool


@dataclass(frozen=True)
class ThrusterLoads:
    """A thruster: its body id, site id, unit direction (3,) body frame, the
    table (time after start s, thrust N; empty for the exponential law), start
    (N,) s and scale (N,); the exponential law's level (N,) N (zero for a
    table), its tail-off start, time constant and cutoff, s after start
    (`sepmj.core.vparts.Thruster`)."""

    name: str
    body: int
    site: int
    direction: np.ndarray
    time_s: np.ndarray
    thrust_n: np.ndarray
    start_s: np.ndarray
    scale: np.ndarray
    level_n: np.ndarray
    tail_off_start_s: float = 0.0
    tail_off_time_constant_s: float = 1.0
    cutoff_time_s: float = 0.0

    def impulse_to(self, t_s: float) -> np.ndarray:
        """(N,) N s, the law's impulse from its start to run time t_s (scale applied):
        zero outside the table, or before the start and past the cutoff of the
        exponential law."""
        tau = t_s - self.start_s
        if not len(self.time_s):
            x = np.clip(tau, 0.0, self.cutoff_time_s)
            flat = np.minimum(x, self.tail_off_start_s)
            tail = np.maximum(x - self.tail_off_start_s, 0.0)
            tc = self.tail_off_time_constant_s
            return self.level_n * (flat + tc * (1.0 - np.exp(-tail / tc))) * self.scale
        ts, fs = self.time_s, self.thrust_n
        knots = np.concatenate([[0.0], np.cumsum(0.5 * np.diff(ts) * (fs[1:] + fs[:-1]))])
        x = np.clip(tau, ts[0], ts[-1])
        i = np.clip(np.searchsorted(ts, x, side="right") - 1, 0, len(ts) - 2)
        part = 0.5 * (x - ts[i]) * (fs[i] + np.interp(x, ts, fs))
        return (knots[i] + part) * self.scale

    def mean_thrust(self, t_s: float, dt_s: float) -> np.ndarray:
        """(N,) N: the law's mean over the step [t_s, t_s + dt_s], the force that
        gives the step its exact impulse."""
        return (self.impulse_to(t_s + dt_s) - self.impulse_to(t_s)) / dt_s


@dataclass(frozen=True)
class HingeLoads:
    """A hinge torque: body and parent ids, axis (3,) in the body frame, (N,) N m."""

    name: str
    body: int
    parent: int
    axis: np.ndarray
    torque_n_m: np.ndarray


@dataclass(frozen=True)
class Env:
    """The environment switches and tables of the force pass."""

    atmosphere: bool
    us76: bool
    const_rho_kg_m3: float
    const_t_k: float
    wind: bool
    wind_tab: tuple
    azimuth_deg: float
    gravity: bool
    earth_rotation: bool
    omega_rad_s: np.ndarray
    # The WGS-84 Earth in ECI (`environment.earth = "wgs84"`): J2 gravity, no
    # apparent accelerations, air turning with the Earth, geodetic altitude.
    wgs84: bool = False


def altitude_m(pos_m: np.ndarray) -> np.ndarray:
    """Altitude above the spherical Earth of launch-frame points (N, 3) -> (N,), m."""
    return np.sqrt(pos_m[:, 0] ** 2 + pos_m[:, 1] ** 2 + (pos_m[:, 2] + R_EARTH_M) ** 2) - R_EARTH_M


def air_at(env: Env, alt: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(density kg/m^3, speed of sound m/s) at altitudes (N,)."""
    if env.us76:
        a = atmosphere.us76(alt)
    else:
        a = atmosphere.isa_constant(
            alt, density_kg_m3=env.const_rho_kg_m3, temperature_k=env.const_t_k
        )
    return a.density_kg_m3, a.speed_of_sound_m_s


def com_velocity(b: BodyLoads, qvel, xpos, xipos, rot) -> tuple[np.ndarray, np.ndarray]:
    """A body's CoM velocity (N, 3) world frame, m/s, and body rates (N, 3) rad/s."""
    d = b.qvel_adr
    if b.dof == 3:
        return qvel[:, d : d + 3], np.zeros((len(qvel), 3))
    w_loc = qvel[:, d + 3 : d + 6]
    v = qvel[:, d : d + 3] + cross(matvec(rot, w_loc), xipos[:, b.id] - xpos[:, b.id])
    return v, w_loc


def loads(
    t_s: float,
    dt_s: float,
    qvel: np.ndarray,
    xpos: np.ndarray,
    xipos: np.ndarray,
    xmat: np.ndarray,
    site_xpos: np.ndarray,
    bodies: tuple[BodyLoads, ...],
    thrusters: tuple[ThrusterLoads, ...],
    hinges: tuple[HingeLoads, ...],
    hinge_on: np.ndarray,
    env: Env,
    xfrc: np.ndarray,
    prox: tuple | None = None,
) -> dict[str, np.ndarray]:
    """Write every load into xfrc (N, nbody, 6), zeroed first.

    Args:
        t_s: run time, s; dt_s: the step, s (a thruster's force is its mean over it).
            qvel (N, nv); xpos, xipos (N, nbody, 3); xmat (N, nbody, 9);
        site_xpos (N, nsite, 3): MuJoCo's state at the step's start.
        hinge_on: (N, len(hinges)) bool, the hinges engaged.
        prox: the wakes and covered faces, as the compiled pass takes them
            (`proximity.Proximity.args`; its wake_out is not written); None: none.

    Returns:
        "mach", "q_pa" and "q_ratio", each (N, len(bodies)): every body's Mach
        number, free-stream dynamic pressure and q_wake / q_inf.
    """
    n = len(qvel)
    xfrc[:] = 0.0
    mach = np.zeros((n, len(bodies)))
    qdyn = np.zeros((n, len(bodies)))
    ratio = np.ones((n, len(bodies)))
    rots = xmat.reshape(n, -1, 3, 3)
    if prox is None:
        order, ca_f = range(len(bodies)), np.ones((n, len(bodies)))
        w_int = np.zeros((0, 6), np.int64)
    else:
        order, ca_f, w_int, w_prm, w_tab, w_on, w_cds, _ = prox
    lead: dict[int, tuple] = {}  # body index -> (v_air, Mach, C_D, base diameter)

    def add(body: int, f: np.ndarray, at: np.ndarray | None, m: np.ndarray | None = None) -> None:
        xfrc[:, body, :3] += f
        mom = np.zeros_like(f) if m is None else m
        if at is not None:
            mom = mom + cross(at - xipos[:, body], f)
        xfrc[:, body, 3:] += mom

    for k in order:
        b = bodies[k]
        rot = rots[:, b.id]
        com = xipos[:, b.id]
        v, w_loc = com_velocity(b, qvel, xpos, xipos, rot)
        m = b.mass_kg[:, None]
        if env.wgs84:
            if env.gravity:
                add(b.id, m * wgs84.gravity_j2(com), None)
        else:
            if env.gravity:
                add(b.id, m * gravity.gravity_accel(com), None)
            if env.earth_rotation:
                add(b.id, m * earth.apparent_accel(com, v, env.omega_rad_s), None)
        if not env.atmosphere:
            continue
        if env.wgs84:
            alt = wgs84.ecef_to_geodetic(com)[2]
            v_air = wgs84.air_velocity_eci(com, v)
        else:
            alt = altitude_m(com)
            w = wind.wind_velocity(alt, *env.wind_tab, env.azimuth_deg) if env.wind else 0.0
            v_air = v - w
        rho, sound = air_at(env, alt)
        speed = np.linalg.norm(v_air, axis=1)
        mach[:, k] = speed / sound
        qdyn[:, k] = 0.5 * rho * speed**2
        for j in np.nonzero(w_int[:, 1] == k)[0]:  # the wakes this body flies in
            lk, ls, fs, canopy, nm = w_int[j, 0], w_int[j, 2], w_int[j, 3], w_int[j, 4], w_int[j, 5]
            v_l, m_l, cd_l, d_l = lead[lk]
            if canopy:
                cd_l = wake.CANOPY_CD0
                d_l = wake.canopy_diameter_m(w_cds[:, j])
            ax, rad = wake.offsets(site_xpos[:, fs], site_xpos[:, ls], v_l, d_l)
            r_j = wake.q_ratio(
                ax, rad, cd_l, m_l, w_prm[:, j, 0], w_prm[:, j, 1], w_prm[:, j, 2],
                w_tab[j, 0, :nm], w_tab[j, 1, :nm],
            )  # fmt: skip
            ratio[:, k] *= np.where(w_on[:, j], r_j, 1.0)
        cd_k = np.array(b.cd, dtype=float)
        lead[k] = (v_air, speed / sound, cd_k, np.sqrt(4.0 * b.area_m2 / np.pi))
        if not b.has_aero:
            continue
        qs = qdyn[:, k] * b.area_m2 * ratio[:, k]
        if b.table is not None:
            a = aero_loads(
                b.table, rot, v_air, w_loc, rho * ratio[:, k], sound, b.area_m2, b.length_m,
                b.ca_scale * ca_f[:, k],
            )  # fmt: skip
            lead[k] = (*lead[k][:2], cd_k + a.ca, lead[k][3])
            local = np.stack([b.cg_x_m - b.moment_ref_m, -b.cg_y_m, -b.cg_z_m], axis=1)
            ref = xpos[:, b.id] + matvec(rot, local)
            add(b.id, a.force_n, ref, a.moment_nm)
        unit = np.divide(v_air, speed[:, None], out=np.zeros_like(v_air), where=speed[:, None] > 0)
        add(b.id, -(qs * b.cd)[:, None] * unit, None)
        if b.dof == 6:
            half = np.divide(0.5, speed, out=np.zeros_like(speed), where=speed > 0)
            mb = np.stack(
                [
                    b.span_m * b.span_m * half * b.clp * w_loc[:, 0],
                    b.chord_m * b.chord_m * half * b.cmq * w_loc[:, 1],
                    b.span_m * b.span_m * half * b.cnr * w_loc[:, 2],
                ],
                axis=1,
            )
            add(b.id, np.zeros((n, 3)), None, matvec(rot, mb * qs[:, None]))
    for th in thrusters:
        f = th.mean_thrust(t_s, dt_s)[:, None] * matvec(rots[:, th.body], th.direction)
        add(th.body, f, site_xpos[:, th.site])
    for k, h in enumerate(hinges):
        tau = (h.torque_n_m * hinge_on[:, k])[:, None] * matvec(rots[:, h.body], h.axis)
        add(h.body, np.zeros((n, 3)), None, tau)
        add(h.parent, np.zeros((n, 3)), None, -tau)
    return {"mach": mach, "q_pa": qdyn, "q_ratio": ratio}
