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
from sepmj.physics import atmosphere, earth, wind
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
                "between worlds (a dispersion); what can: separation.*, and per body, "
                "spring, thruster, joint and weld: "
                + "; ".join(f"{k}.NAME.{{{','.join(sorted(v))}}}" for k, v in PER_WORLD.items())
            )


def varies_per_world(path: str) -> bool:
    """Whether the engine takes a numeric path's value per world (an override, a
    dispersion): the separation state and the `PER_WORLD` fields."""
    parts = path.split(".")
    if parts[0] == "separation":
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
        sim = (LoopSim if self.loop else BatchSim)(c.model, self.n, self.nthread)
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

    def initial_state(self, qpos: np.ndarray, qvel: np.ndarray, model: mujoco.MjModel) -> None:
        """Turn and move the stack, as built, to the separation state, in place.

        The stack's CG (all bodies' mass) is at (downrange, cross-range,
        altitude) with the airspeed Mach * a along (flight path angle, heading),
        the stack axis at incidence (alpha, beta) to it, turning at the body
        rates (roll, pitch, yaw) about the CG.
        """
        c, sc = self.compiled, self.sc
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
        self, trace: bool = True, step_callback: Callable[[int, int], None] | None = None
    ) -> VehicleResult:
        """Fly every world from t = 0 to analysis.end_after_release_s.

        Args:
            trace: keep the bodies' states every trace interval.
            step_callback: called as step_callback(k, steps) after step k (from 1; a
                campaign's progress and stop requests); it does not change results.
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
            sim.forward()
            live = ~failed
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
            out = {"mach": mach_k, "q_pa": q_k}
            if trace and k % every == 0:
                self._record(tr, t, sim, bid, bodies, out, d_rel, clear)
            if k == steps:
                break
            errors = sim.step(np.nonzero(~failed)[0] if failed.any() else None)
            bad = ~np.all(np.isfinite(sim.qpos), axis=1) | ~np.all(np.isfinite(sim.qvel), axis=1)
            for w in np.nonzero((bad | np.isin(np.arange(n), list(errors))) & ~failed)[0]:
                failed[w] = True
                fail_t[w] = t + dt
                fail_reason[w] = errors.get(int(w), "state not finite (diverged)")
            if step_callback is not None:
                step_callback(k + 1, steps)
        for name, ts in released_at.items():
            if np.isfinite(ts[0]):
                events.append((float(ts[0]), f"{name} released"))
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
        )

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
                    [env.atmosphere, env.us76, env.wind, env.gravity, env.earth_rotation], np.int64
                ),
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
