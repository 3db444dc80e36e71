"""The vehicle engine's start: the stack, as built, turned and moved to the
separation state (the flat Earth's `[separation]`) or the WGS-84 Earth's
`[geodetic]` one, rigidly about the stack's CG."""

from __future__ import annotations

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation

from sepmj.core import vpaths
from sepmj.physics import atmosphere, wgs84, wind
from sepmj.sim.nbody import forces


class EngineStart:
    """Mixed into `VehicleEngine`: needs its sc, n, compiled and value()."""

    def _geodetic_start(self) -> tuple[np.ndarray, np.ndarray, Rotation, np.ndarray]:
        """The stack CG's ECI position and velocity (N, 3), the stack's turn to ECI
        and its angular velocity (N, 3) in ECI, from [geodetic] (WGS-84 Earth)."""
        g = self.sc.geodetic
        lat, lon, alt = (self.value(f"geodetic.{k}") for k in ("lat_deg", "lon_deg", "alt_m"))
        st = [
            wgs84.initial_state(
                lat[w], lon[w], alt[w], np.asarray(g.v_ned_m_s), np.asarray(g.euler_deg),
                np.radians(g.rates_deg_s), g.rates_wrt,
            )
            for w in range(self.n)
        ]  # fmt: skip
        r = np.stack([s["r_eci_m"] for s in st])
        v = np.stack([s["v_eci_m_s"] for s in st])
        mat = wgs84.dcm_from_quat(np.stack([s["quat_eci_body_wxyz"] for s in st]))
        om_w = np.einsum("nij,nj->ni", mat, np.stack([s["omega_body_inertial_rad_s"] for s in st]))
        return r, v, Rotation.from_matrix(mat), om_w

    def initial_state(self, qpos: np.ndarray, qvel: np.ndarray, model: mujoco.MjModel) -> None:
        """Turn and move the stack, as built, to the separation state, in place.

        The stack's CG (all bodies' mass) is at (downrange, cross-range,
        altitude) with the airspeed Mach * a along (flight path angle, heading),
        the stack axis at incidence (alpha, beta) to it, turning at the body
        rates (roll, pitch, yaw) about the CG. On the WGS-84 Earth the CG's state
        and the stack's attitude and rates come from [geodetic] instead
        (`wgs84.initial_state`, in ECI); each body is placed about the CG alike.
        """
        sc = self.sc
        if sc.environment.earth == "wgs84":
            p0, v0, rot, om_w = self._geodetic_start()
            self._place(qpos, qvel, model, p0, v0, rot, rot.as_matrix(), om_w)
            return
        s = {k: self.value(f"separation.{k}") for k in vpaths._scalar_paths(sc.separation)}
        gamma, psi = np.radians(s["flight_path_angle_deg"]), np.radians(s["heading_deg"])
        e_v = np.stack([np.cos(gamma) * np.cos(psi), np.cos(gamma) * np.sin(psi), np.sin(gamma)], 1)
        rot = Rotation.from_euler(
            "ZY",
            np.stack(
                [
                    psi - np.radians(s["sideslip_deg"]),
                    -(gamma + np.radians(s["angle_of_attack_deg"])),
                ],
                1,
            ),
        )
        mat = rot.as_matrix()
        env = sc.environment
        alt = s["altitude_m"]
        if env.atmosphere_model == "us76":
            sound = atmosphere.us76(alt).speed_of_sound_m_s
        else:
            sound = atmosphere.isa_constant(
                alt,
                density_kg_m3=env.constant_density_kg_m3,
                temperature_k=env.constant_temperature_k,
            ).speed_of_sound_m_s
        w = env.wind_profile
        gust = wind.wind_velocity(
            alt, w.altitude_m, w.speed_m_s, w.direction_from_deg, env.azimuth_deg
        )
        v0 = (s["mach"] * sound)[:, None] * e_v + (gust if env.wind else 0.0)
        om_b = np.radians(
            np.stack([s["roll_rate_deg_s"], s["pitch_rate_deg_s"], s["yaw_rate_deg_s"]], 1)
        )
        om_w = np.einsum("nij,nj->ni", mat, om_b)
        p0 = np.stack([s["downrange_m"], s["crossrange_m"], alt], 1)
        self._place(qpos, qvel, model, p0, v0, rot, mat, om_w)

    def _place(self, qpos, qvel, model, p0, v0, rot, mat, om_w) -> None:
        """Each body's state, in place, for the stack's CG at p0 moving at v0 (N, 3),
        turned by rot (mat: its (N, 3, 3) matrices) and turning at om_w (N, 3),
        world frame."""
        c, sc = self.compiled, self.sc
        # the stack's CG at qpos0: each body's CoM in the stack frame, by mass
        d = mujoco.MjData(model)
        mujoco.mj_kinematics(model, d)
        masses = np.stack([self.value(f"bodies.{b}.mass_kg") for b in sc.body_names], 1)
        coms = np.array([d.xipos[c.body[b]] for b in sc.body_names])
        # body by body, not a matrix product: BLAS rounds differently with the
        # batch's size, and a world must not depend on its batch (a Monte Carlo
        # chunk is a pure function of its samples)
        m_sum, m_r = np.zeros((self.n, 1)), np.zeros((self.n, 3))
        for k in range(len(sc.body_names)):
            m_sum += masses[:, k : k + 1]
            m_r += masses[:, k : k + 1] * coms[k]
        cg = m_r / m_sum  # (N, 3)
        for k, b in enumerate(sc.body_names):
            i, a, dv = c.body[b], c.qpos_adr[b], c.qvel_adr[b]
            r_origin = d.xpos[i] - cg  # body frame origin from the CG, stack frame
            pos = p0 + np.einsum("nij,nj->ni", mat, r_origin)
            vel = v0 + forces.cross(om_w, np.einsum("nij,nj->ni", mat, r_origin))
            if sc.bodies[k].dof == 3:
                qpos[:, a : a + 3] = pos - c.body_pos0[k]
                qvel[:, dv : dv + 3] = vel
                continue
            q = (rot * Rotation.from_quat(c.body_quat0[k], scalar_first=True)).as_quat(
                scalar_first=True
            )
            qpos[:, a : a + 3] = pos
            qpos[:, a + 3 : a + 7] = q
            body_rot = Rotation.from_quat(q, scalar_first=True).as_matrix()
            qvel[:, dv : dv + 3] = vel
            qvel[:, dv + 3 : dv + 6] = np.einsum("nji,nj->ni", body_rot, om_w)
