"""The vehicle engine's inputs: its sim, and the arrays its force passes take.

`EngineInputs` is the part of `VehicleEngine` that turns the scenario and the
per-world values (`VehicleEngine.value`) into what a run needs: the batch with
its per-world model fields, the environment, each body's, thruster's and
hinge's loads, the parachutes' arrays and the mortar, packed as
`sepmj.sim.nbody.kernel` takes them.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial.transform import Rotation

from sepmj.physics import earth, wind
from sepmj.physics.aero import AeroTable
from sepmj.sim.nbody import forces, kernel
from sepmj.sim.nbody.build import hinge_axis
from sepmj.sim.nbody.perworld import _MASS_FIELDS
from sepmj.sim.sims import BatchSim, LoopSim


class EngineInputs:
    """Mixed into `VehicleEngine`: needs its sc, n, nthread, loop, compiled,
    overrides and value()."""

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
                level_n=self.value(f"thrusters.{t.name}.level_n"),
                tail_off_start_s=t.tail_off_start_s,
                tail_off_time_constant_s=t.tail_off_time_constant_s,
                cutoff_time_s=t.cutoff_time_s,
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

    def _chutes(self) -> dict:
        """The parachute pass's arrays (`kernel.parachute_pass`)."""
        c, n, sc = self.compiled, self.n, self.sc
        c_int = np.zeros((len(sc.parachutes), len(kernel.CHUTE_INTS)), np.int64)
        c_prm = np.zeros((n, len(sc.parachutes), len(kernel.CHUTE_COLUMNS)))
        for k, p in enumerate(sc.parachutes):
            c_int[k] = (
                c.body[p.body], c.qvel_adr[p.body], c.body[p.carrier], c.site[p.attach_site],
                c.tendon[f"{p.name}_riser"], c.qvel_adr[p.carrier], sc.body(p.carrier).dof,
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

    def _mortar(self, sim, qv: np.ndarray, p, ids: np.ndarray) -> None:
        """Parachute p's mortar in worlds ids, as the paper case's (`sim.events`):
        the canopy leaves its stowage point at the mortar speed along the mortar
        direction, relative to the carrier as it was; the carrier recoils by
        m_canopy / m_carrier of it (momentum kept; about the carrier's CG too).
        qv (N, nv): the velocities at the step's time, kicked in place
        (`sepmj.sim.nbody.midstep`)."""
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
        v_stow = qv[ids, b : b + 3].copy()
        if body.dof == 6:
            v_stow += forces.cross(np.einsum("nij,nj->ni", rot, qv[ids, b + 3 : b + 6]), r)
        qv[ids, a : a + 3] = v_stow + dv
        j = m_c[:, None] * dv  # the mortar's impulse on the canopy, N s
        qv[ids, b : b + 3] -= j / m_b[:, None]
        if body.dof == 6:
            inertia = np.stack(
                [self.value(f"bodies.{p.carrier}.{x}_kg_m2")[ids] for x in ("ixx", "iyy", "izz")], 1
            )
            torque_w = forces.cross(r, -j)
            qv[ids, b + 3 : b + 6] += np.einsum("nji,nj->ni", rot, torque_w) / inertia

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
        nt = max([len(t.time_s) for t in thrusters] + [3])  # 3: the exponential law's row
        thr_int = np.array([(t.body, t.site, len(t.time_s)) for t in thrusters], np.int64)
        thr_tab = np.zeros((len(thrusters), 2, nt))
        for k, t in enumerate(thrusters):
            thr_tab[k, 0, : len(t.time_s)], thr_tab[k, 1, : len(t.time_s)] = t.time_s, t.thrust_n
            if not len(t.time_s):  # the exponential law: its constants in the table's row
                thr_tab[k, 0, :3] = (
                    t.tail_off_start_s, t.tail_off_time_constant_s, t.cutoff_time_s,
                )  # fmt: skip
        e = self.sc.environment
        return {
            "bodies": (bint, bprm, *kernel.pad_tables(tables)),
            "thrusters": (
                thr_int.reshape(-1, 3),
                np.array([t.direction for t in thrusters]).reshape(-1, 3),
                thr_tab,
                np.stack([t.start_s for t in thrusters], 1) if thrusters else np.zeros((n, 0)),
                np.stack([t.scale for t in thrusters], 1) if thrusters else np.zeros((n, 0)),
                np.stack([t.level_n for t in thrusters], 1) if thrusters else np.zeros((n, 0)),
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
