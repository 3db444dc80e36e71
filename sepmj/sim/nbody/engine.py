"""The vehicle engine: N worlds of any vehicle, stepped in lockstep.

Each step, on `sims.BatchSim` (or the plain `sims.LoopSim`, bit for bit the same):

1. MuJoCo's position and velocity stages at the state, the pairs' distance
   sensors with them;
2. the mechanisms' events: welds off at their release times, hinges and balls
   engaged from their engage time until their release time or angle;
3. each pair's d_rel and clearance are measured (minima, recontact, the safe
   distance, analysis times), and every trace interval the bodies' states;
4. the force pass (`sepmj.sim.nbody.forces`) writes `xfrc_applied`;
5. `mj_step` advances every live world; a world whose state stops being finite,
   or that MuJoCo rejects, is marked failed with its time and reason.

Per-world values of the scenario's numeric paths (`sepmj.core.vpaths`) come as
(N,) overrides: mass properties, spring stiffness and stroke go into the
model's per-world fields; the rest (release times, torques, thrust scales,
aerodynamic scales, the separation state) into the engine's arrays.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation

from sepmj.core import vpaths
from sepmj.core.errors import SepmjError
from sepmj.core.vschema import VehicleScenario
from sepmj.physics import atmosphere, earth, wgs84, wind
from sepmj.physics.aero import AeroTable
from sepmj.sim.nbody import forces, kernel
from sepmj.sim.nbody.build import Compiled, build, hinge_axis
from sepmj.sim.nbody.results import PairResult, VehicleResult
from sepmj.sim.nbody.watch import PairWatch
from sepmj.sim.sims import BatchSim, LoopSim

# Fields of a body that go into the model per world.
_MASS_FIELDS = ("mass_kg", "ixx_kg_m2", "iyy_kg_m2", "izz_kg_m2")
_AERO_FIELDS = (
    "ref_area_m2", "ref_length_m", "ref_span_m", "ref_chord_m", "moment_ref_m", "ca_scale", "cd",
    "clp_const", "cmq_const", "cnr_const",
)  # fmt: skip
# The fields of each named array that the engine reads per world (`VehicleEngine.value`);
# every other numeric path is read from the scenario, the same in every world.
PER_WORLD = {
    "bodies": frozenset((*_MASS_FIELDS, *(f"aero.{f}" for f in _AERO_FIELDS))),
    "springs": frozenset(("stiffness_n_m", "compression_m")),
    "thrusters": frozenset(("start_time_s", "scale")),
    "joints": frozenset(("torque_n_m", "engage_time_s", "release_time_s")),
    "welds": frozenset(("release_time_s",)),
    "parachutes": frozenset(
        (
            "eject_time_s",
            "mortar_speed_m_s",
            "bag_cd_s_m2",
            "reefed_cd_s_m2",
            "full_cd_s_m2",
            "disreef_time_s",
            "reefed_fill_time_s",
            "full_fill_time_s",
            "fill_exponent",
            "cd_s_scale",
            "riser_length_m",
            "riser_stiffness_n_m",
            "riser_damping_ratio",
        )
    ),  # fmt: skip
}


def check_per_world(paths) -> None:
    """SepmjError for the first path that cannot vary between worlds: one that
    changes the geometry, or one the engine reads from the scenario alone."""
    for p in paths:
        if ".geometry." in p or ".placement." in p or p.startswith("sites.") or ".x_cg_m" in p:
            raise SepmjError(f"'{p}' changes the geometry: it cannot vary between worlds")
        if not varies_per_world(p):  # it would be read from the scenario, silently
            raise SepmjError(
                f"'{p}' is the same in every world of the vehicle engine: it cannot vary "
                "between worlds (a dispersion); what can: separation.*, geodetic.*, and per body, "
                "spring, thruster, joint, weld and parachute: "
                + "; ".join(f"{k}.NAME.{{{','.join(sorted(v))}}}" for k, v in PER_WORLD.items())
            )


def varies_per_world(path: str) -> bool:
    """Whether the engine takes a numeric path's value per world (an override, a
    dispersion): the start state ([separation], or [geodetic] on the WGS-84
    Earth) and the `PER_WORLD` fields."""
    parts = path.split(".")
    if parts[0] in ("separation", "geodetic"):
        return True
    return len(parts) >= 3 and ".".join(parts[2:]) in PER_WORLD.get(parts[0], ())


class VehicleEngine:
    """N worlds of a vehicle scenario.

    Args:
        sc: the vehicle scenario (validated).
        n: number of worlds.
        overrides: named dotted path (`sepmj.core.vpaths`) -> (n,) values.
        nthread: threads of the batch (results do not depend on it).
        loop: step with the plain one-world loop (`LoopSim`) instead of the batch.
    """

    def __init__(
        self,
        sc: VehicleScenario,
        n: int = 1,
        overrides: Mapping[str, np.ndarray] | None = None,
        *,
        nthread: int = 1,
        loop: bool = False,
    ) -> None:
        if n < 1:
            raise ValueError(f"n must be >= 1, got {n}")
        known = set(vpaths.scalar_paths(sc))
        self.overrides = {}
        for p, v in (overrides or {}).items():
            if p not in known:
                raise SepmjError(f"'{p}' is not a numeric parameter of vehicle '{sc.name}'")
            a = np.broadcast_to(np.asarray(v, dtype=float), (n,)).copy()
            self.overrides[p] = a
        check_per_world(self.overrides)
        self.sc, self.n, self.nthread, self.loop = sc, n, nthread, loop
        self.compiled: Compiled = build(sc)

    def value(self, path: str) -> np.ndarray:
        """(N,) per-world values of a numeric path."""
        if path in self.overrides:
            return self.overrides[path]
        return np.full(self.n, float(vpaths.get_path(self.sc, path)))

    # ------------------------------------------------------------------ setup

    def _sim(self):
        c = self.compiled
        sim = (LoopSim if self.loop else BatchSim)(c.model, self.n, self.nthread, persistent=True)
        mass_ov = [
            p for p in self.overrides if p.startswith("bodies.") and p.split(".")[2] in _MASS_FIELDS
        ]
        if mass_ov:
            mass, inertia = sim.field("body_mass"), sim.field("body_inertia")
            for b in self.sc.bodies:
                i = c.body[b.name]
                mass[:, i] = self.value(f"bodies.{b.name}.mass_kg")
                if b.dof == 6:
                    inertia[:, i] = np.stack(
                        [self.value(f"bodies.{b.name}.{a}_kg_m2") for a in ("ixx", "iyy", "izz")], 1
                    )
                else:
                    inertia[:, i] = 1e-6 * mass[:, i : i + 1]
        if any(p.startswith("springs.") for p in self.overrides):
            k, ls = sim.field("tendon_stiffness"), sim.field("tendon_lengthspring")
            for s in self.sc.springs:
                t = c.tendon[s.name]
                k[:, t] = self.value(f"springs.{s.name}.stiffness_n_m")
                ls[:, t, 0] = c.spring_length0_m[s.name] + self.value(
                    f"springs.{s.name}.compression_m"
                )
        if any(p.startswith("parachutes.") for p in self.overrides):  # the risers
            k, ls = sim.field("tendon_stiffness"), sim.field("tendon_lengthspring")
            for pc in self.sc.parachutes:
                t = c.tendon[f"{pc.name}_riser"]
                k[:, t] = self.value(f"parachutes.{pc.name}.riser_stiffness_n_m")
                ls[:, t, 1] = self.value(f"parachutes.{pc.name}.riser_length_m")
        sim.set_const()
        return sim

    def _env(self) -> forces.Env:
        e = self.sc.environment
        w = e.wind_profile
        return forces.Env(
            atmosphere=e.atmosphere,
            us76=e.atmosphere_model == "us76",
            const_rho_kg_m3=e.constant_density_kg_m3,
            const_t_k=e.constant_temperature_k,
            wind=e.wind,
            wind_tab=(
                np.asarray(w.altitude_m),
                np.asarray(w.speed_m_s),
                np.asarray(w.direction_from_deg),
            ),
            azimuth_deg=e.azimuth_deg,
            gravity=e.gravity,
            earth_rotation=e.earth_rotation,
            omega_rad_s=earth.earth_rate(e.latitude_deg, e.azimuth_deg),
            wgs84=e.earth == "wgs84",
        )

    def _bodies(self) -> tuple[forces.BodyLoads, ...]:
        c, out = self.compiled, []
        for b in self.sc.bodies:
            a = b.aero
            d = b.geometry.diameter_m if b.geometry is not None else 0.0

            def val(field, default, b=b, a=a):
                v = (
                    self.value(f"bodies.{b.name}.aero.{field}")
                    if a is not None
                    else np.zeros(self.n)
                )
                return np.where(v > 0, v, default) if default is not None else v

            area = val("ref_area_m2", math.pi * d * d / 4)
            length = val("ref_length_m", d)
            has_table = a is not None and len(a.mach) > 0
            out.append(
                forces.BodyLoads(
                    name=b.name,
                    id=c.body[b.name],
                    dof=b.dof,
                    qvel_adr=c.qvel_adr[b.name],
                    mass_kg=self.value(f"bodies.{b.name}.mass_kg"),
                    table=AeroTable.from_scenario(a) if has_table else None,
                    area_m2=area,
                    length_m=length,
                    span_m=np.where(val("ref_span_m", None) > 0, val("ref_span_m", None), length),
                    chord_m=np.where(
                        val("ref_chord_m", None) > 0, val("ref_chord_m", None), length
                    ),
                    moment_ref_m=val("moment_ref_m", None),
                    cg_x_m=np.full(self.n, b.x_cg_m),
                    cg_y_m=np.full(self.n, b.y_cg_m),
                    cg_z_m=np.full(self.n, b.z_cg_m),
                    ca_scale=val("ca_scale", None) if a is not None else np.ones(self.n),
                    cd=val("cd", None),
                    clp=val("clp_const", None),
                    cmq=val("cmq_const", None),
                    cnr=val("cnr_const", None),
                    has_aero=a is not None,
                )
            )
        return tuple(out)

    def _thrusters(self) -> tuple[forces.ThrusterLoads, ...]:
        c = self.compiled
        return tuple(
            forces.ThrusterLoads(
                name=t.name,
                body=c.body[t.body],
                site=c.site[t.site],
                direction=np.asarray(t.direction, float) / np.linalg.norm(t.direction),
                time_s=np.asarray(t.time_s, float),
                thrust_n=np.asarray(t.thrust_n, float),
                start_s=self.value(f"thrusters.{t.name}.start_time_s"),
                scale=self.value(f"thrusters.{t.name}.scale"),
            )
            for t in self.sc.thrusters
        )

    def _hinges(self) -> tuple[forces.HingeLoads, ...]:
        c = self.compiled
        return tuple(
            forces.HingeLoads(
                name=j.name,
                body=c.body[j.body],
                parent=c.body[j.parent],
                axis=hinge_axis(j) if j.kind == "hinge" else np.zeros(3),
                torque_n_m=self.value(f"joints.{j.name}.torque_n_m"),
            )
            for j in self.sc.joints
        )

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

    # ------------------------------------------------------------------ run

    def run(
        self,
        trace: bool = True,
        step_callback: Callable[[int, int], None] | None = None,
        inputs: list | None = None,
    ) -> VehicleResult:
        """Fly every world from t = 0 to analysis.end_after_release_s.

        Args:
            trace: keep the bodies' states every trace interval.
            step_callback: called as step_callback(k, steps) after step k (from 1; a
                campaign's progress and stop requests); it does not change results.
            inputs: a list to append each step's (eq_active, xfrc_applied) to,
                copies: what MuJoCo was given (a benchmark replays them to time
                MuJoCo alone on the same trajectory, `tools/bench_bodies.py`).
        """
        sc, c, n = self.sc, self.compiled, self.n
        m = c.model
        dt = m.opt.timestep
        sim = self._sim()
        self.initial_state(sim.qpos, sim.qvel, m)
        bodies, thrusters, hinges = self._bodies(), self._thrusters(), self._hinges()
        env = self._env()
        packed = self._pack(bodies, thrusters, hinges, env)
        h_rel0, h_axis = self._hinge_refs()
        h_angle = np.zeros((n, len(hinges)))
        mach_k = np.zeros((n, len(bodies)))
        q_k = np.zeros((n, len(bodies)))
        weld_t = {w.name: self.value(f"welds.{w.name}.release_time_s") for w in sc.welds}
        # a parachute's stowage pin releases at ejection, as a weld does
        weld_t.update(
            {p.name: self.value(f"parachutes.{p.name}.eject_time_s") for p in sc.parachutes}
        )
        chutes = self._chutes()
        ejected = np.zeros((n, len(sc.parachutes)), bool)
        t_ls = np.full((n, len(sc.parachutes)), np.inf)
        cds = np.zeros((n, len(sc.parachutes)))
        riser_prev = np.zeros((n, len(sc.parachutes)))
        j_on = {j.name: self.value(f"joints.{j.name}.engage_time_s") for j in sc.joints}
        j_off = {j.name: self.value(f"joints.{j.name}.release_time_s") for j in sc.joints}
        released_at = {name: np.full(n, np.nan) for name in list(weld_t) + list(j_off)}
        angle_released = {j.name: np.zeros(n, bool) for j in sc.joints}
        a_cfg = sc.analysis
        watch = PairWatch(sc, n, a_cfg)
        steps = int(round(a_cfg.end_after_release_s / dt))
        every = max(1, int(round(a_cfg.trace_interval_s / dt)))
        failed = np.zeros(n, bool)
        fail_t = np.full(n, np.nan)
        fail_reason = [""] * n
        tr: dict[str, list] = {}
        sens_adr = [int(m.sensor_adr[c.sensor[p.name]]) for p in sc.pairs]
        bid = np.array([c.body[b] for b in sc.body_names])
        events: list[tuple[float, str]] = []
        for k in range(steps + 1):
            t = k * dt
            # events: welds and joints
            eq_before = np.array(sim.eq_active, copy=True)
            for name, tr_s in weld_t.items():
                on = t < tr_s
                newly = ~on & np.isnan(released_at[name])
                released_at[name][newly] = t
                sim.eq_active[:, c.eq[name][0]] = on
            engaged = np.zeros((n, len(sc.joints)), bool)
            for jk, j in enumerate(sc.joints):
                on = (t >= j_on[j.name]) & (t < j_off[j.name]) & ~angle_released[j.name]
                newly = ~on & (t >= j_on[j.name]) & np.isnan(released_at[j.name])
                released_at[j.name][newly] = t
                for e in c.eq[j.name]:
                    sim.eq_active[:, e] = on
                engaged[:, jk] = on
            for pk, p in enumerate(sc.parachutes):  # the mortar
                newly = released_at[p.name] == t
                if newly.any():
                    self._mortar(sim, p, np.nonzero(newly)[0])
                ejected[:, pk] = np.isfinite(released_at[p.name])
            # the last step left the state's position and velocity stages computed
            # (a persistent batch); worlds whose constraints changed redo them
            changed = np.any(sim.eq_active != eq_before, axis=1)
            if k == 0:
                sim.forward()
            elif changed.any():
                sim.forward(ids=np.nonzero(changed)[0])
            live = ~failed
            for pk in range(len(sc.parachutes)):  # line stretch: the riser first taut
                length = sim.ten_length[:, chutes["c_int"][pk, 4]]
                riser = chutes["riser_m"][:, pk]
                taut = ejected[:, pk] & np.isinf(t_ls[:, pk]) & (length >= riser)
                if taut.any():  # the crossing, within the step (the filling clock's start)
                    grow = length - riser_prev[:, pk]
                    f = np.clip((riser - riser_prev[:, pk]) / np.where(grow > 0, grow, 1.0), 0, 1)
                    t_ls[taut, pk] = (t - dt + f * dt)[taut]
                riser_prev[:, pk] = length
            d_rel = (
                np.linalg.norm(
                    np.stack(
                        [sim.xipos[:, c.body[p.a]] - sim.xipos[:, c.body[p.b]] for p in sc.pairs], 1
                    ),
                    axis=2,
                )
                if sc.pairs
                else np.zeros((n, 0))
            )
            clear = sim.sensordata[:, sens_adr] if sc.pairs else np.zeros((n, 0))
            watch.update(t, d_rel, clear, live)
            # hinge angles: release at an angle
            if hinges:
                kernel.hinge_angles(sim.xquat, packed["h_int"], h_rel0, h_axis, h_angle)
                for jk, j in enumerate(sc.joints):
                    if j.kind == "hinge" and j.release_angle_deg > 0:
                        hit = np.abs(h_angle[:, jk]) >= j.release_angle_deg
                        angle_released[j.name] |= hit
            kernel.force_pass(
                t, sim.qvel, sim.xpos, sim.xipos, sim.xmat, sim.site_xpos, *packed["bodies"],
                *packed["thrusters"], packed["h_int"], packed["h_axis"], packed["h_torque"],
                engaged, *packed["env"], sim.xfrc_applied, mach_k, q_k,
            )  # fmt: skip
            if sc.parachutes:
                kernel.parachute_pass(
                    t, sim.qvel, sim.xipos, sim.site_xpos, sim.ten_length, sim.ten_velocity,
                    chutes["c_int"], chutes["c_prm"], ejected, t_ls, *packed["env"][:3],
                    packed["env"][4], sim.xfrc_applied, cds,
                )  # fmt: skip
            out = {"mach": mach_k, "q_pa": q_k}
            if trace and k % every == 0:
                self._record(tr, t, sim, bid, bodies, out, d_rel, clear)
            if k == steps:
                break
            if inputs is not None:
                inputs.append(
                    (np.array(sim.eq_active, copy=True), np.array(sim.xfrc_applied, copy=True))
                )
            errors = sim.step(
                np.nonzero(~failed)[0] if failed.any() else None, stage=mujoco.mjtStage.mjSTAGE_VEL
            )
            bad = ~np.all(np.isfinite(sim.qpos), axis=1) | ~np.all(np.isfinite(sim.qvel), axis=1)
            for w in np.nonzero((bad | np.isin(np.arange(n), list(errors))) & ~failed)[0]:
                failed[w] = True
                fail_t[w] = t + dt
                fail_reason[w] = errors.get(int(w), "state not finite (diverged)")
            if step_callback is not None:
                step_callback(k + 1, steps)
        chute_names = {p.name for p in sc.parachutes}
        for name, ts in released_at.items():
            if np.isfinite(ts[0]):
                what = "ejected" if name in chute_names else "released"
                events.append((float(ts[0]), f"{name} {what}"))
        for pk, p in enumerate(sc.parachutes):
            if np.isfinite(t_ls[0, pk]):
                events.append((float(t_ls[0, pk]), f"{p.name} line stretch"))
        events.sort()
        pairs = watch.results()
        arrays = {key: np.stack(v) for key, v in tr.items()} if trace else None
        return VehicleResult(
            scenario=sc,
            compiled=c,
            body_names=sc.body_names,
            pairs=pairs,
            release_time_s=released_at,
            failed=failed,
            fail_time_s=fail_t,
            fail_reason=fail_reason,
            trace=arrays,
            events=events,
            line_stretch_s={p.name: t_ls[:, pk].copy() for pk, p in enumerate(sc.parachutes)},
        )

    def _chutes(self) -> dict:
        """The parachute pass's arrays (`kernel.parachute_pass`)."""
        c, n, sc = self.compiled, self.n, self.sc
        c_int = np.zeros((len(sc.parachutes), len(kernel.CHUTE_INTS)), np.int64)
        c_prm = np.zeros((n, len(sc.parachutes), len(kernel.CHUTE_COLUMNS)))
        for k, p in enumerate(sc.parachutes):
            c_int[k] = (
                c.body[p.body], c.qvel_adr[p.body], c.body[p.carrier], c.site[p.attach_site],
                c.tendon[f"{p.name}_riser"],
            )  # fmt: skip
            v = {col: self.value(f"parachutes.{p.name}.{col}") for col in kernel.CHUTE_COLUMNS[:-1]}
            k_r = self.value(f"parachutes.{p.name}.riser_stiffness_n_m")
            m_c = self.value(f"bodies.{p.body}.mass_kg")
            zeta = self.value(f"parachutes.{p.name}.riser_damping_ratio")
            v["riser_damping_n_s_m"] = 2.0 * zeta * np.sqrt(k_r * m_c)
            for j, col in enumerate(kernel.CHUTE_COLUMNS):
                c_prm[:, k, j] = v[col]
        riser = np.stack(
            [self.value(f"parachutes.{p.name}.riser_length_m") for p in sc.parachutes], 1
        ) if sc.parachutes else np.zeros((n, 0))  # fmt: skip
        return {"c_int": c_int, "c_prm": c_prm, "riser_m": riser}

    def _mortar(self, sim, p, ids: np.ndarray) -> None:
        """Parachute p's mortar in worlds ids, as the paper case's (`sim.events`):
        the canopy leaves its stowage point at the mortar speed along the mortar
        direction, relative to the carrier as it was; the carrier recoils by
        m_canopy / m_carrier of it (momentum kept; about the carrier's CG too)."""
        c = self.compiled
        ic, ib = c.body[p.body], c.body[p.carrier]
        rot = sim.xmat[ids, ib].reshape(-1, 3, 3)
        d = np.asarray(p.mortar_direction, float)
        e = np.einsum("nij,j->ni", rot, d / np.linalg.norm(d))
        m_c = self.value(f"bodies.{p.body}.mass_kg")[ids]
        m_b = self.value(f"bodies.{p.carrier}.mass_kg")[ids]
        dv = self.value(f"parachutes.{p.name}.mortar_speed_m_s")[ids][:, None] * e
        a, b = c.qvel_adr[p.body], c.qvel_adr[p.carrier]
        r = sim.xipos[ids, ic] - sim.xipos[ids, ib]  # the stowage point from the carrier's CG
        body = self.sc.body(p.carrier)
        v_stow = sim.qvel[ids, b : b + 3].copy()
        if body.dof == 6:
            v_stow += forces.cross(np.einsum("nij,nj->ni", rot, sim.qvel[ids, b + 3 : b + 6]), r)
        sim.qvel[ids, a : a + 3] = v_stow + dv
        j = m_c[:, None] * dv  # the mortar's impulse on the canopy, N s
        sim.qvel[ids, b : b + 3] -= j / m_b[:, None]
        if body.dof == 6:
            inertia = np.stack(
                [self.value(f"bodies.{p.carrier}.{x}_kg_m2")[ids] for x in ("ixx", "iyy", "izz")], 1
            )
            torque_w = forces.cross(r, -j)
            sim.qvel[ids, b + 3 : b + 6] += np.einsum("nji,nj->ni", rot, torque_w) / inertia

    def _pack(self, bodies, thrusters, hinges, env) -> dict:
        """The force pass's arrays (`sepmj.sim.nbody.kernel.force_pass`)."""
        n = self.n
        tables = [b.table for b in bodies if b.table is not None]
        bint = np.zeros((len(bodies), len(kernel.BODY_INTS)), np.int64)
        bprm = np.zeros((n, len(bodies), len(kernel.BODY_COLUMNS)))
        ti = 0
        for k, b in enumerate(bodies):
            has_t = b.table is not None
            bint[k] = (
                b.id, b.dof, b.qvel_adr, b.has_aero, ti if has_t else -1,
                len(b.table.mach) if has_t else 0, len(b.table.alpha_rad) if has_t else 0,
            )  # fmt: skip
            ti += has_t
            for j, col in enumerate(kernel.BODY_COLUMNS):
                bprm[:, k, j] = getattr(b, col)
        nt = max([len(t.time_s) for t in thrusters] + [2])
        thr_int = np.array([(t.body, t.site, len(t.time_s)) for t in thrusters], np.int64)
        thr_tab = np.zeros((len(thrusters), 2, nt))
        for k, t in enumerate(thrusters):
            thr_tab[k, 0, : len(t.time_s)], thr_tab[k, 1, : len(t.time_s)] = t.time_s, t.thrust_n
        e = self.sc.environment
        return {
            "bodies": (bint, bprm, *kernel.pad_tables(tables)),
            "thrusters": (
                thr_int.reshape(-1, 3),
                np.array([t.direction for t in thrusters]).reshape(-1, 3),
                thr_tab,
                np.stack([t.start_s for t in thrusters], 1) if thrusters else np.zeros((n, 0)),
                np.stack([t.scale for t in thrusters], 1) if thrusters else np.zeros((n, 0)),
            ),
            "h_int": np.array([(h.body, h.parent) for h in hinges], np.int64).reshape(-1, 2),
            "h_axis": np.array([h.axis for h in hinges]).reshape(-1, 3),
            "h_torque": np.stack([h.torque_n_m for h in hinges], 1) if hinges else np.zeros((n, 0)),
            "env": (
                np.array(
                    [
                        env.atmosphere,
                        env.us76,
                        env.wind,
                        env.gravity,
                        env.earth_rotation,
                        env.wgs84,
                    ],
                    np.int64,
                ),  # fmt: skip
                float(e.constant_temperature_k),
                float(e.constant_density_kg_m3),
                np.asarray(env.omega_rad_s, float),
                np.ascontiguousarray(wind.wind_table(*env.wind_tab, env.azimuth_deg)),
            ),
        }

    def _hinge_refs(self) -> tuple[np.ndarray, np.ndarray]:
        """Each joint's parent-to-body turn at the start (J, 4) and its axis (J, 3)."""
        c, names = self.compiled, self.sc.body_names
        rel0, axes = [], []
        for j in self.sc.joints:
            qp = Rotation.from_quat(c.body_quat0[names.index(j.parent)], scalar_first=True)
            qb = Rotation.from_quat(c.body_quat0[names.index(j.body)], scalar_first=True)
            rel0.append((qp.inv() * qb).as_quat(scalar_first=True))
            axes.append(hinge_axis(j) if j.kind == "hinge" else np.zeros(3))
        return np.array(rel0).reshape(-1, 4), np.array(axes).reshape(-1, 3)

    def _record(self, tr, t, sim, bid, bodies, out, d_rel, clear) -> None:
        n = self.n
        rots = sim.xmat.reshape(n, -1, 3, 3)
        vel = np.empty((n, len(bodies), 3))
        rates = np.zeros((n, len(bodies), 3))
        for k, b in enumerate(bodies):
            vel[:, k], rates[:, k] = forces.com_velocity(
                b, sim.qvel, sim.xpos, sim.xipos, rots[:, b.id]
            )
        for key, v in (
            ("t_s", np.full(n, t)),
            ("pos_m", sim.xipos[:, bid]),
            ("origin_m", sim.xpos[:, bid]),
            ("quat_wxyz", sim.xquat[:, bid]),
            ("vel_m_s", vel),
            ("rates_rad_s", rates),
            ("mach", out["mach"]),
            ("q_pa", out["q_pa"]),
            ("d_rel_m", d_rel),
            ("clearance_m", clear),
        ):
            tr.setdefault(key, []).append(np.array(v, copy=True))


def simulate(sc: VehicleScenario, *, trace: bool = True) -> VehicleResult:
    """One world of sc."""
    return VehicleEngine(sc, 1).run(trace=trace)


__all__ = ["PairResult", "VehicleEngine", "VehicleResult", "simulate"]
