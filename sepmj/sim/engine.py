"""The batch engine: N worlds of one compiled model, stepped in lockstep.

One engine serves every run count: a nominal run is a batch of one, FOSM a batch
of 2n+1, Monte Carlo a batch of N. Each step:

1. `sepmj.sim.kinematics` gives positions, force sites and tendon lengths in closed
   form from qpos;
2. events fire: clamp release, bag ejection, line stretch (disreef is on the
   parachute's clock);
3. `sepmj.sim.stepforces` evaluates every world's aerodynamic, thrust, gravity,
   Earth-rotation, parachute and riser-damping loads in one compiled pass, with
   the force modules' own kernels, and writes them to `xfrc_applied` at each
   body's CoM;
4. `mujoco.batch.Batch.step` advances all live worlds in C on a thread pool.

Per-world numbers reach the simulation two ways: model fields (masses,
inertias, spring and riser stiffness and length) through `Batch.expand`, read
back afterwards; every other float of the scenario as an (N,) array in a
batched copy of the Scenario tree.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import mujoco
import numba
import numpy as np
from scipy.spatial.transform import Rotation

from sepmj.core.errors import SepmjError
from sepmj.core.scenario import Scenario, get_path, replace_path, scalar_paths
from sepmj.physics import atmosphere, earth, vec, wind
from sepmj.physics.aero import AeroTable
from sepmj.sim import kinematics, stepforces
from sepmj.sim.model import PayloadSplit, Vehicle, build, split_payload
from sepmj.sim.sims import BatchSim, LoopSim
from sepmj.sim.stepforces import OUT

# Paths whose per-world values go into the compiled model (read back afterwards).
MODEL_PATHS = (
    "booster.mass_kg",
    "booster.ixx_kg_m2",
    "booster.iyy_kg_m2",
    "booster.izz_kg_m2",
    "payload.mass_kg",
    "payload.ixx_kg_m2",
    "payload.iyy_kg_m2",
    "payload.izz_kg_m2",
    "parachute.mass_kg",
    "spring.stiffness_n_m",
    "spring.compression_m",
    "parachute.riser_stiffness_n_m",
    "parachute.riser_length_m",
)
# Paths that change geometry: one value for the whole batch.
STRUCTURAL_PATHS = ("booster.x_cg_m", "payload.x_cg_m")

# Clearance sensor cutoff when not tracing. Clearances above it read as the
# cutoff, which cannot change the reported minima: the clearance at the end of
# the spring stroke is about the 0.1 m spring stroke, far below the cutoff.
CLEARANCE_CUTOFF_M = 2.0

# Collision runs only where a contact can exist (see the loop): MuJoCo makes a
# contact only between geoms closer than their margin, and d_rel - r_sum is a
# lower bound on the clearance. The slack covers round-off between sepmj's
# kinematics and MuJoCo's (1e-12 m) many times over.
CONTACT_GATE_SLACK_M = 0.01

# MuJoCo's own bound on a sane state (mjMAXVAL): beyond it mj_step warns
# (BADQPOS, BADQVEL, BADQACC). The engine applies the same bound itself, so a
# diverging world fails at the same step, for the same reason, on the batch and
# on the one-MjData loop, whichever warnings each path's MuJoCo reports.
MAX_STATE = 1e10
FAIL_NONFINITE = f"diverged state (non-finite, or |qpos|, |qvel| or |qacc| > {MAX_STATE:g})"
FAIL_WARNING = "MuJoCo warning"

# Trace series copied from the force pass's diagnostics: trace name -> column.
TRACE_FROM_FORCE_PASS = {
    "mach_booster": "mach_booster",
    "mach_payload": "mach_payload",
    "q_booster": "q_booster_pa",
    "q_payload": "q_payload_pa",
    "alpha_booster": "alpha_booster_rad",
    "alpha_payload": "alpha_payload_rad",
    "drag_booster": "axial_booster_n",
    "drag_payload": "axial_payload_n",
    "thrust": "thrust_n",
    "chute_drag": "chute_drag_n",
    "chute_cd_s": "chute_cd_s_m2",
}
FAIL_ERROR = "MuJoCo error"


def batched_scenario(sc: Scenario, overrides: Mapping[str, np.ndarray], n: int) -> Scenario:
    """A copy of sc whose every float leaf is an (n,) float array.

    Args:
        sc: the base scenario.
        overrides: dotted path -> (n,) values; other leaves are broadcast.
        n: number of worlds.
    """
    known = set(scalar_paths())
    for p in overrides:
        if p not in known:
            raise SepmjError(f"'{p}' is not a numeric scenario parameter")
    out = sc
    for p in known:
        v = overrides[p] if p in overrides else get_path(sc, p)
        arr = np.broadcast_to(np.asarray(v, dtype=float), (n,)).copy()
        arr.flags.writeable = False
        out = replace_path(out, p, arr)
    return out


@dataclass
class Trace:
    """Time series of a run, sampled every `Analysis.trace_interval_s`.

    Every array has a leading (T, N, ...) layout: T samples of N worlds.
    Positions are the bodies' frame origins (each stage's CG as in Table 2; the
    parachute's point mass), world (launch-site) frame, m; quaternions w-first.
    """

    t_s: list = field(default_factory=list)
    series: dict = field(default_factory=dict)

    def add(self, t: float, **values: np.ndarray) -> None:
        self.t_s.append(t)
        for k, v in values.items():
            self.series.setdefault(k, []).append(np.array(v, copy=True))

    def arrays(self) -> dict[str, np.ndarray]:
        out = {k: np.stack(v) for k, v in self.series.items()}
        out["t_s"] = np.asarray(self.t_s)
        return out


@dataclass(frozen=True)
class RunResult:
    """Outputs of a batch of N worlds.

    Attributes:
        analysis_times_s: (A,) analysis times after release, s.
        d_rel_m: (N, A) CG-to-CG distance (Eq. 5.12) at the analysis times, m.
        rel_pos_m: (N, A, 3) payload CG minus booster CG, launch-site frame, m.
        min_clearance_m, min_clearance_time_s: (N,) smallest surface-to-surface
            distance after release, and when (after release).
        min_clearance_after_stroke_m: (N,) the same, after the spring stroke ends.
        recontact: (N,) bool, clearance reached the recontact threshold.
        stroke_end_s: (N,) spring stroke end after release, s (interpolated).
        line_stretch_s: (N,) line stretch after release, s (inf if never).
        mach_at_sep, payload_axial_n_at_sep: (N,) at clamp release.
        grid_t_s: (G,) times after release of the d_rel grid; d_rel_grid_m (N, G).
        failed: (N,) bool; fail_reason: list of str ('' for good worlds);
        fail_time_s: (N,) s, nan for good worlds.
        model_values: path -> (N,) values read back from the compiled models.
        sensor_world_steps: world-steps that ran the clearance sensor (benchmarks).
        contact_world_steps: world-steps that ran collision (benchmarks).
        trace: the time series, or None.
    """

    analysis_times_s: np.ndarray
    d_rel_m: np.ndarray
    rel_pos_m: np.ndarray
    min_clearance_m: np.ndarray
    min_clearance_time_s: np.ndarray
    min_clearance_after_stroke_m: np.ndarray
    recontact: np.ndarray
    stroke_end_s: np.ndarray
    line_stretch_s: np.ndarray
    mach_at_sep: np.ndarray
    payload_axial_n_at_sep: np.ndarray
    grid_t_s: np.ndarray
    d_rel_grid_m: np.ndarray
    failed: np.ndarray
    fail_reason: list
    fail_time_s: np.ndarray
    model_values: dict
    sensor_world_steps: int = 0
    trace: Trace | None = None
    contact_world_steps: int = 0


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _after_step(qpos, qvel, qvel_before, dt, acc, warning, warn_count, failed, warned):
    """The per-step screen after a step, in one pass over the batch.

    acc = (qvel - qvel_before) / dt, in place (the step's qacc, semi-implicit
    Euler). The state is sane when every qpos, qvel and acc entry is finite
    and within MAX_STATE in magnitude. warn_count (N,) becomes each
    world's total of MuJoCo warnings, and warned (N,) bool marks the live
    worlds whose total grew.

    Args:
        qpos, qvel: (N, nq), (N, nv), the batch's (strided) views.
        warning: (N, mjNWARNING, 2) the batch's warning counters.
        failed: (N,) bool, worlds already failed (not screened for warnings).

    Returns:
        (every world's state sane, any world warned).
    """
    finite = True
    new_warning = False
    for w in range(qvel.shape[0]):
        for i in range(qvel.shape[1]):
            v = qvel[w, i]
            a = (v - qvel_before[w, i]) / dt
            acc[w, i] = a
            finite = finite and abs(v) <= MAX_STATE and abs(a) <= MAX_STATE  # NaN: False
        for i in range(qpos.shape[1]):
            finite = finite and abs(qpos[w, i]) <= MAX_STATE
        total = 0
        for j in range(warning.shape[1]):
            total += warning[w, j, 0]
        warned[w] = total > warn_count[w] and not failed[w]
        new_warning = new_warning or warned[w]
        warn_count[w] = total
    return finite, new_warning


def _col(x: np.ndarray) -> np.ndarray:
    return x[:, None]


def _rotmat(gamma: np.ndarray, psi: np.ndarray) -> np.ndarray:
    """Body-to-world rotation with x along (gamma, psi) and zero roll. (N, 3, 3)."""
    return Rotation.from_euler("ZY", np.stack([psi, -gamma], axis=1)).as_matrix()


class Engine:
    """N worlds of a scenario on one `mujoco.batch.Batch`.

    Args:
        sc: the scenario (validated).
        n: number of worlds.
        overrides: dotted path -> (n,) per-world values of numeric leaves.
        nthread: threads of the batch (0: all CPUs). Results do not depend on it.
        vehicle: a compiled vehicle of sc, to reuse.
    """

    def __init__(
        self,
        sc: Scenario,
        n: int = 1,
        overrides: Mapping[str, np.ndarray] | None = None,
        *,
        nthread: int = 0,
        vehicle: Vehicle | None = None,
    ) -> None:
        if n < 1:
            raise ValueError(f"n must be >= 1, got {n}")
        overrides = {k: np.asarray(v, dtype=float) for k, v in (overrides or {}).items()}
        for p, v in overrides.items():
            if v.shape not in ((n,), ()):
                raise ValueError(f"override '{p}' has shape {v.shape}, expected ({n},)")
            if p in STRUCTURAL_PATHS and np.ptp(np.broadcast_to(v, (n,))) > 0:
                raise SepmjError(f"'{p}' changes the geometry: it cannot vary between worlds")
        structural = {p: v for p, v in overrides.items() if p in STRUCTURAL_PATHS}
        for p, v in structural.items():
            sc = replace_path(sc, p, float(np.broadcast_to(v, (n,))[0]))
        self.scenario = sc
        self.n = n
        self.vehicle = vehicle if vehicle is not None and not structural else build(sc)
        self._layout = kinematics.Layout.of(self.vehicle.model, tuple(self.vehicle.site.values()))
        self._clearance_sensor = mujoco.mj_name2id(
            self.vehicle.model, mujoco.mjtObj.mjOBJ_SENSOR, "clearance"
        )
        self.p = batched_scenario(sc, overrides, n)
        self.nthread = nthread
        self._model_overrides = {k: v for k, v in overrides.items() if k in MODEL_PATHS}
        self.aero_b = AeroTable.from_scenario(sc.aero.booster)
        self.aero_p = AeroTable.from_scenario(sc.aero.payload)
        env = sc.environment
        w = env.wind_profile
        self.wind_tab = (
            np.asarray(w.altitude_m),
            np.asarray(w.speed_m_s),
            np.asarray(w.direction_from_deg),
        )
        self.environment = stepforces.Environment(
            switches=np.array(
                [
                    env.atmosphere,
                    env.atmosphere_model == "us76",
                    env.wind,
                    env.gravity,
                    env.earth_rotation,
                ],
                dtype=np.int64,
            ),
            const_t_k=float(env.constant_temperature_k),
            const_rho_kg_m3=float(env.constant_density_kg_m3),
            omega_rad_s=earth.earth_rate(env.latitude_deg, env.azimuth_deg),
            wind_tab=np.ascontiguousarray(wind.wind_table(*self.wind_tab, env.azimuth_deg)),
        )

    # ------------------------------------------------------------------ setup

    def _atm(self, alt_m: np.ndarray) -> atmosphere.Atmosphere:
        env = self.scenario.environment
        if env.atmosphere_model == "constant":
            return atmosphere.isa_constant(
                alt_m,
                density_kg_m3=env.constant_density_kg_m3,
                temperature_k=env.constant_temperature_k,
            )
        return atmosphere.us76(alt_m)

    def _apply_model_values(self, b) -> dict[str, np.ndarray]:
        """Write per-world model fields, and read every one back."""
        v, p, n = self.vehicle, self.p, self.n
        ib, ip, ic = (v.body[k] for k in ("booster", "payload", "chute"))
        ts, tr = v.tendon["spring"], v.tendon["riser"]
        ov = self._model_overrides
        if any(k.startswith(("booster.", "payload.", "parachute.mass")) for k in ov):
            mass = b.field("body_mass")
            inertia = b.field("body_inertia")
            mass[:, ib] = p.booster.mass_kg
            inertia[:, ib] = np.stack(
                [p.booster.ixx_kg_m2, p.booster.iyy_kg_m2, p.booster.izz_kg_m2], axis=1
            )
            ipos = b.field("body_ipos")
            for i in range(n):
                sp = self._split(i, p.payload.mass_kg, p.payload, p.parachute.mass_kg)
                mass[i, ip] = sp.struct_mass_kg
                ipos[i, ip] = (sp.struct_com_x_m, 0.0, 0.0)
                inertia[i, ip] = sp.struct_inertia_kg_m2
            mass[:, ic] = p.parachute.mass_kg
        if "spring.stiffness_n_m" in ov or "parachute.riser_stiffness_n_m" in ov:
            k = b.field("tendon_stiffness")
            k[:, ts] = p.spring.stiffness_n_m
            k[:, tr] = p.parachute.riser_stiffness_n_m
        if "spring.compression_m" in ov or "parachute.riser_length_m" in ov:
            ls = b.field("tendon_lengthspring")
            clamped = v.spring_free_length_m - self.scenario.spring.compression_m
            ls[:, ts, 0] = clamped + p.spring.compression_m
            ls[:, tr, 1] = p.parachute.riser_length_m
        b.set_const()
        return self.model_values(b)

    def _split(self, i: int, mass_kg, inertia, chute_kg) -> PayloadSplit:
        """World i's payload structure, the stage less its stowed parachute.

        mass_kg, chute_kg: (N,) kg; inertia: anything with (N,) ixx/iyy/izz_kg_m2,
        or an (N, 3) array, kg m^2 about the stage CG.
        """
        if isinstance(inertia, np.ndarray):
            ii = tuple(float(x) for x in inertia[i])
        else:
            ii = (
                float(inertia.ixx_kg_m2[i]),
                float(inertia.iyy_kg_m2[i]),
                float(inertia.izz_kg_m2[i]),
            )
        return split_payload(float(mass_kg[i]), ii, float(chute_kg[i]), self.vehicle.stowage_x_m)

    def stow(self, b, model_values: dict[str, np.ndarray]) -> None:
        """Carry the stowed parachute in the payload body, every world.

        The payload body takes the whole stage's mass, inertia and CG (its frame
        origin); the chute's point mass stays out of the dynamics (no force on
        it) and rides at the stowage point: no constraint to solve.
        """
        ip = self.vehicle.body["payload"]
        b.field("body_mass")[:, ip] = model_values["payload.mass_kg"]
        b.field("body_ipos")[:, ip] = 0.0
        b.field("body_inertia")[:, ip] = np.stack(
            [model_values[f"payload.{a}_kg_m2"] for a in ("ixx", "iyy", "izz")], axis=1
        )
        b.set_const()

    def unstow(self, b, model_values: dict[str, np.ndarray], ids: np.ndarray) -> None:
        """Bag ejection's model change in worlds ids: back to the compiled split."""
        ip = self.vehicle.body["payload"]
        inertia = np.stack(
            [model_values[f"payload.{a}_kg_m2"] for a in ("ixx", "iyy", "izz")], axis=1
        )
        mass, ipos, inert = b.field("body_mass"), b.field("body_ipos"), b.field("body_inertia")
        for i in ids:
            sp = self._split(
                i, model_values["payload.mass_kg"], inertia, model_values["parachute.mass_kg"]
            )
            mass[i, ip] = sp.struct_mass_kg
            ipos[i, ip] = (sp.struct_com_x_m, 0.0, 0.0)
            inert[i, ip] = sp.struct_inertia_kg_m2
        b.set_const()

    def model_values(self, b) -> dict[str, np.ndarray]:
        """Per-world parameter values as the compiled models hold them. (N,) each."""
        v = self.vehicle
        field_ = b.field_values

        mass, inertia = field_("body_mass"), field_("body_inertia")
        ipos = field_("body_ipos")
        k, ls = field_("tendon_stiffness"), field_("tendon_lengthspring")
        ib, ip, ic = (v.body[x] for x in ("booster", "payload", "chute"))
        ts, tr = v.tendon["spring"], v.tendon["riser"]
        mp = mass[:, ip] + mass[:, ic]
        # the stage's transverse inertia about its CG, undoing the split
        stow_x = v.stowage_x_m
        xs = ipos[:, ip, 0]
        transverse = mass[:, ic] * stow_x**2 + mass[:, ip] * xs**2
        clamped = v.spring_free_length_m - self.scenario.spring.compression_m
        return {
            "booster.mass_kg": mass[:, ib].copy(),
            "booster.ixx_kg_m2": inertia[:, ib, 0].copy(),
            "booster.iyy_kg_m2": inertia[:, ib, 1].copy(),
            "booster.izz_kg_m2": inertia[:, ib, 2].copy(),
            "payload.mass_kg": mp.copy(),
            "payload.ixx_kg_m2": inertia[:, ip, 0].copy(),
            "payload.iyy_kg_m2": (inertia[:, ip, 1] + transverse).copy(),
            "payload.izz_kg_m2": (inertia[:, ip, 2] + transverse).copy(),
            "parachute.mass_kg": mass[:, ic].copy(),
            "spring.stiffness_n_m": k[:, ts].copy(),
            "spring.compression_m": (ls[:, ts, 0] - clamped).copy(),
            "parachute.riser_stiffness_n_m": k[:, tr].copy(),
            "parachute.riser_length_m": ls[:, tr, 1].copy(),
        }

    def _bounding_radii(self) -> float:
        """Booster plus payload radius about their frame origins, m.

        Clearance >= d_rel - r_sum by the triangle inequality, d_rel measured
        between the frame origins.
        """
        m, v = self.vehicle.model, self.vehicle
        r = 0.0
        for name in ("booster", "payload"):
            b = v.body[name]
            sel = np.nonzero((m.geom_bodyid == b) & (m.geom_contype | m.geom_conaffinity > 0))[0]
            r += float(np.max(np.linalg.norm(m.geom_pos[sel], axis=1) + m.geom_rbound[sel]))
        return r

    def _initial_state(self, qpos: np.ndarray, qvel: np.ndarray) -> None:
        """Place the clamped stack at the separation state, every world."""
        v, s = self.vehicle, self.p.separation
        gamma = np.radians(s.flight_path_angle_deg)
        psi = np.radians(s.heading_deg)
        e_v = np.stack(
            [np.cos(gamma) * np.cos(psi), np.cos(gamma) * np.sin(psi), np.sin(gamma)], axis=1
        )
        rot = _rotmat(gamma + np.radians(s.angle_of_attack_deg), psi - np.radians(s.sideslip_deg))
        p0 = np.stack([s.downrange_m, s.crossrange_m, s.altitude_m], axis=1)
        sound = self._atm(s.altitude_m).speed_of_sound_m_s
        v_air = _col(s.mach * sound) * e_v
        env = self.scenario.environment
        w = wind.wind_velocity(s.altitude_m, *self.wind_tab, env.azimuth_deg) if env.wind else 0.0
        v0 = v_air + w
        om_b = np.radians(
            np.stack([s.roll_rate_deg_s, s.pitch_rate_deg_s, s.yaw_rate_deg_s], axis=1)
        )
        om_w = np.einsum("nij,nj->ni", rot, om_b)
        local = v.qpos0_pos  # (3, 3): booster, payload, chute at qpos0
        mb, mp = self.p.booster.mass_kg, self.p.payload.mass_kg
        cg_local = (mb[:, None] * local[0] + mp[:, None] * local[1]) / (mb + mp)[:, None]
        quat = Rotation.from_matrix(rot).as_quat(scalar_first=True)
        for k, name in enumerate(("booster", "payload", "chute")):
            r_local = local[k] - cg_local
            pos = p0 + rot @ (local[k] - local[0])
            vel = v0 + np.cross(om_w, np.einsum("nij,nj->ni", rot, r_local))
            a, d = v.qpos_adr[name], v.qvel_adr[name]
            if name == "chute":
                qpos[:, a : a + 3] = pos - local[k]
                qvel[:, d : d + 3] = vel
            else:
                qpos[:, a : a + 3] = pos
                qpos[:, a + 3 : a + 7] = quat
                qvel[:, d : d + 3] = vel
                qvel[:, d + 3 : d + 6] = om_b

    def force_inputs(self, model_values: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
        """The force pass's per-world parameters and model ids.

        Args:
            model_values: path -> (N,) values read back from the compiled models.

        Returns:
            params (N, len(stepforces.PARAM_COLUMNS)) and idx (len(IDX_NAMES),) int64.
        """
        p, v, n = self.p, self.vehicle, self.n
        k_riser = model_values["parachute.riser_stiffness_n_m"]
        m_c = model_values["parachute.mass_kg"]
        t_disreef = p.clamp.release_time_s + (
            p.parachute.full_start_launch_s - p.parachute.launch_clock_at_release_s
        )
        prm = stepforces.pack_params(
            {
                "mass_booster_kg": model_values["booster.mass_kg"],
                "mass_payload_struct_kg": model_values["payload.mass_kg"] - m_c,
                "mass_chute_kg": m_c,
                "area_booster_m2": p.aero.booster.ref_area_m2,
                "length_booster_m": p.aero.booster.ref_length_m,
                "ca_scale_booster": p.aero.booster.ca_scale,
                "ca_factor_clamped_booster": p.clamp.booster_ca_factor_clamped,
                "area_payload_m2": p.aero.payload.ref_area_m2,
                "length_payload_m": p.aero.payload.ref_length_m,
                "ca_scale_payload": p.aero.payload.ca_scale,
                "thrust_level_n": p.thrust.level_n,
                "thrust_tail_off_start_s": p.thrust.tail_off_start_s,
                "thrust_tail_off_tau_s": p.thrust.tail_off_time_constant_s,
                "thrust_cutoff_s": p.thrust.cutoff_time_s,
                "bag_cd_s_m2": p.parachute.bag_cd_s_m2,
                "reefed_cd_s_m2": p.parachute.reefed_cd_s_m2,
                "full_cd_s_m2": p.parachute.full_cd_s_m2,
                "reefed_fill_time_s": p.parachute.reefed_fill_time_s,
                "full_fill_time_s": p.parachute.full_fill_time_s,
                "fill_exponent": p.parachute.fill_exponent,
                "cd_s_scale": p.parachute.cd_s_scale,
                "disreef_time_s": t_disreef,
                "riser_damping_n_s_m": 2.0
                * p.parachute.riser_damping_ratio
                * np.sqrt(k_riser * m_c),
                "riser_stiffness_n_m": k_riser,
                "riser_length_m": model_values["parachute.riser_length_m"],
            },
            n,
        )
        idx = np.array(
            [v.body[x] for x in ("booster", "payload", "chute")]
            + [v.qvel_adr[x] for x in ("booster", "payload", "chute")]
            + [
                v.site[x]
                for x in (
                    "booster_aero_ref",
                    "payload_aero_ref",
                    "booster_nozzle",
                    "payload_riser_attach",
                    "chute_apex",
                )
            ]
            + [v.tendon["riser"], v.site["payload_chute_stowage"]],
            dtype=np.int64,
        )
        return prm, idx

    # ------------------------------------------------------------------ run

    # diverging worlds overflow before they are caught and marked failed
    @np.errstate(over="ignore", invalid="ignore")
    def run(
        self,
        *,
        trace: bool = False,
        grid_interval_s: float = 0.05,
        step_callback=None,
        reference: bool = False,
    ) -> RunResult:
        """Simulate every world from separation to the end of the analysis.

        Args:
            trace: keep time series (for recordings and plots; small N only).
            grid_interval_s: spacing of the d_rel grid kept for every world, s.
            step_callback: called as f(step, nsteps) after each step (progress).
            reference: step with the plain one-MjData-per-world loop instead of
                the batch (the reference the batch is tested against).

        Returns:
            The run's outputs.
        """
        sc, p, v, n = self.scenario, self.p, self.vehicle, self.n
        m = v.model
        dt = float(m.opt.timestep)
        sim = (LoopSim if reference else BatchSim)(m, n, self.nthread)
        model_values = self._apply_model_values(sim)
        self.stow(sim, model_values)
        if not trace:
            # Readings above the cutoff come back as the cutoff; MuJoCo skips the
            # geom pairs whose bounding spheres are farther apart, the bulk of
            # the sensor's cost. Exact for the minima: see CLEARANCE_CUTOFF_M.
            sim.field("sensor_cutoff")[:, self._clearance_sensor] = CLEARANCE_CUTOFF_M
        qpos, qvel = sim.qpos, sim.qvel
        eq, xfrc = sim.eq_active, sim.xfrc_applied
        self._initial_state(qpos, qvel)
        eq[:, v.eq["clamp"]] = 1.0
        sens = sim.sensordata
        # a copy: bag ejection moves the payload's CoM (written to the model too)
        body_ipos = np.array(
            np.broadcast_to(sim.field_values("body_ipos"), (n, m.nbody, 3)), dtype=float
        )
        kin_buf = kinematics.empty(self._layout, n)
        kin = kinematics.kinematics(self._layout, qpos, body_ipos)
        ten_len = kin.ten_length
        warn = sim.warning
        r_sum = self._bounding_radii()
        sel = (m.geom_contype | m.geom_conaffinity) > 0
        contact_gate = 2 * float(np.max(m.geom_margin[sel], initial=0.0)) + CONTACT_GATE_SLACK_M
        contact_world_steps = 0
        half_dt = 0.5 * dt
        acc_prev = np.zeros(qvel.shape)
        qvel_before = np.zeros(qvel.shape)
        sensor_on = np.ones(n, bool)
        sensor_world_steps = 0

        t_rel0 = sc.clamp.release_time_s
        t_release = p.clamp.release_time_s
        t_eject = t_release + (
            p.parachute.reefed_start_launch_s - p.parachute.launch_clock_at_release_s
        )
        t_end = t_rel0 + sc.analysis.end_after_release_s
        nsteps = int(math.ceil(t_end / dt - 1e-9))
        k_release = np.rint(t_release / dt).astype(np.int64)
        k_eject = np.rint(t_eject / dt).astype(np.int64)

        times = np.asarray(sc.analysis.times_after_release_s) + t_rel0
        grid_t = np.arange(0.0, sc.analysis.end_after_release_s + 1e-9, grid_interval_s)
        trace_every = max(1, int(round(sc.analysis.trace_interval_s / dt)))
        tr = Trace() if trace else None

        ib, ip, ic = (v.body[k] for k in ("booster", "payload", "chute"))
        ts, trz = v.tendon["spring"], v.tendon["riser"]
        sid = v.site
        qv_b, qv_p, qv_c = (v.qvel_adr[k] for k in ("booster", "payload", "chute"))
        L_free = model_values["spring.compression_m"] + (
            v.spring_free_length_m - sc.spring.compression_m
        )
        k_spring = model_values["spring.stiffness_n_m"]
        k_riser = model_values["parachute.riser_stiffness_n_m"]
        L_riser = model_values["parachute.riser_length_m"]
        m_c = model_values["parachute.mass_kg"]
        m_s = model_values["payload.mass_kg"] - m_c

        released = np.zeros(n, bool)
        ejected = np.zeros(n, bool)
        t_ls = np.full(n, np.inf)
        stroke_end = np.full(n, np.nan)
        prev_spring = ten_len[:, ts].copy()
        prev_riser = ten_len[:, trz].copy()
        min_clear = np.full(n, np.inf)
        min_clear_t = np.full(n, np.nan)
        min_clear_after = np.full(n, np.inf)
        recontact = np.zeros(n, bool)
        mach_sep = np.full(n, np.nan)
        axial_sep = np.full(n, np.nan)
        d_at = np.full((n, len(times)), np.nan)
        rel_at = np.full((n, len(times), 3), np.nan)
        d_grid = np.full((n, len(grid_t)), np.nan)
        failed = np.zeros(n, bool)
        fail_reason = [""] * n
        fail_time = np.full(n, np.nan)
        warn_prev = warn[:, :, 0].sum(axis=1).astype(np.int64)
        warned = np.zeros(n, bool)
        prm, idx = self.force_inputs(model_values)
        envk = self.environment
        diag = np.zeros((n, len(stepforces.OUT_COLUMNS)))
        prev_rel = None

        done_stroke = np.zeros(n, bool)
        grid_k = np.rint((grid_t + t_rel0) / dt).astype(np.int64)
        s_stow = sid["payload_chute_stowage"]
        for k in range(nsteps + 1):
            t = k * dt
            # the stowed parachute rides at its stowage point (its mass is in
            # the payload body; its slides carry no force until ejection)
            kinematics.place_at_site(self._layout, qpos, ~ejected, ic, s_stow)
            kin = kinematics.kinematics(self._layout, qpos, body_ipos, kin_buf)
            xpos, xmat = kin.xpos, kin.xmat
            site, ten_len = kin.site_xpos, kin.ten_length
            # The clearance sensor (a convex distance per geom pair, the dearest
            # part of a step) runs only where it can matter: while clamped or in
            # the spring stroke, when tracing, or where the bounding-sphere bound
            # d - r_sum reaches the smallest clearance since the stroke. Elsewhere
            # the true clearance provably exceeds that minimum, so both minima
            # and the recontact flag stay exact.
            d_now = vec.norm(xpos[:, ip] - xpos[:, ib])
            if trace:
                sensor_on = ~failed
            else:
                ref = np.where(done_stroke, min_clear_after, np.inf)
                sensor_on = ~failed & (~released | (d_now - r_sum <= ref))
            sensed = np.nonzero(sensor_on)[0]
            if sensed.size:
                sim.sense(sensed)
            sensor_world_steps += sensed.size
            # Collision (the position stage's largest part) runs only where a
            # contact can exist at this step's positions, which are the ones
            # mj_step collides: elsewhere the bound d - r_sum exceeds every
            # margin, no geom pair can make a contact, and the step is the
            # same with collision off. With the clamp released no equality is
            # active either, and the whole constraint pipeline goes off too.
            contact_on = ~failed & (d_now - r_sum <= contact_gate)
            sim.set_contacts(contact_on, contact_on | ~released)
            contact_world_steps += int(np.count_nonzero(contact_on))
            # ---------------------------------------------------- events
            rel_now = k == k_release
            if rel_now.any():
                eq[rel_now, v.eq["clamp"]] = 0.0
                released |= rel_now
            ej_now = (k == k_eject) & ~failed
            if ej_now.any():
                # Bag ejection. The payload body hands the parachute's mass to
                # the chute's point mass (structure: the split's mass, CoM and
                # inertia; parachute: at the stowage point, moving with it), which
                # keeps the stage's momentum and angular momentum; then the
                # mortar kicks the two apart, momentum conserved.
                e = np.nonzero(ej_now)[0]
                rp = xmat[e, ip].reshape(-1, 3, 3)
                ax_p = rp[:, :, 0]
                vm = p.parachute.mortar_speed_m_s[e]
                v_p = qvel[e, qv_p : qv_p + 6] + half_dt * acc_prev[e, qv_p : qv_p + 6]  # at t
                om_w = np.einsum("nij,nj->ni", rp, v_p[:, 3:])
                v_stow = v_p[:, :3] + np.cross(om_w, site[e, s_stow] - xpos[e, ip])
                qvel[e, qv_c : qv_c + 3] = v_stow - vm[:, None] * ax_p
                qvel[e, qv_p : qv_p + 3] += ((m_c[e] / m_s[e]) * vm)[:, None] * ax_p
                self.unstow(sim, model_values, e)
                body_ipos[e, ip] = sim.field("body_ipos")[e, ip]
                ejected |= ej_now
                # the split payload's CoM (xipos) for this step's loads
                kin = kinematics.kinematics(self._layout, qpos, body_ipos, kin_buf)
                xpos, xmat = kin.xpos, kin.xmat
                site, ten_len = kin.site_xpos, kin.ten_length
            riser_len = ten_len[:, trz]
            stretch_now = ejected & np.isinf(t_ls) & (riser_len >= L_riser)
            if stretch_now.any():
                # the crossing, interpolated within the step, so that the filling
                # clock does not jitter by a step
                grow = riser_len - prev_riser
                frac = (L_riser - prev_riser) / np.where(grow > 0, grow, 1.0)
                t_ls = np.where(stretch_now, t - dt + np.clip(frac, 0.0, 1.0) * dt, t_ls)
            prev_riser = riser_len.copy()

            # ---------------------------------------------------- loads
            # Leapfrog reading of MuJoCo's semi-implicit Euler: the stored qvel
            # is the half-step velocity v(t - dt/2), so the velocity at t is
            # qvel + a dt/2, with a the last step's acceleration. Forces use it,
            # which makes positions second-order accurate (see the half kick).
            qv = qvel + half_dt * acc_prev
            stepforces.loads(
                t, qv, kin, released, ejected, t_ls, prm, idx, envk,
                self.aero_b, self.aero_p, xfrc, diag,
            )  # fmt: skip
            restart = np.nonzero(ej_now)[0] if k else None
            if k == 0 or restart.size:
                # The half kick: start the stored velocity at v(t) - a(t+) dt/2,
                # a(t+) from mj_forward with the loads just written, so that
                # the step lands on v(t + dt/2). At t = 0 for every world; again
                # at bag ejection, where the acceleration jumps (the mortar
                # kick, the stage's split, the bag's drag): leapfrog across a
                # jump in a at a grid point without this restart leaves a
                # velocity error dt/2 (a+ - a-), a first-order error in
                # everything after.
                sim.forward(acc=True, ids=restart)
                rows = slice(None) if restart is None else restart
                a0 = sim.qacc[rows]
                a0 = np.where(np.isfinite(a0), a0, 0.0)
                qvel[rows] = qv[rows] - half_dt * a0
                acc_prev[rows] = a0

            # ---------------------------------------------------- outputs
            rel = xpos[:, ip] - xpos[:, ib]
            d = vec.norm(rel)
            clear = np.where(sensor_on, sens[:, v.clearance_adr], np.inf)
            tr_rel = t - t_release
            after = released & (tr_rel > 0)
            better = after & (clear < min_clear)
            min_clear = np.where(better, clear, min_clear)
            min_clear_t = np.where(better, tr_rel, min_clear_t)
            recontact |= after & (clear <= sc.analysis.recontact_threshold_m)
            sl = ten_len[:, ts]
            crossed = released & np.isnan(stroke_end) & (sl >= L_free)
            if crossed.any():
                frac = (L_free - prev_spring) / np.where(sl > prev_spring, sl - prev_spring, 1.0)
                stroke_end = np.where(
                    crossed, (k - 1 + np.clip(frac, 0.0, 1.0)) * dt - t_release, stroke_end
                )
            prev_spring = sl.copy()
            done_stroke = ~np.isnan(stroke_end)
            min_clear_after = np.where(
                done_stroke, np.minimum(min_clear_after, clear), min_clear_after
            )
            at_sep = k == k_release
            if at_sep.any():
                mach_sep = np.where(at_sep, diag[:, OUT["mach_payload"]], mach_sep)
                axial_sep = np.where(at_sep, diag[:, OUT["axial_payload_n"]], axial_sep)
            for j, ta in enumerate(times):
                s = ta / dt
                k0 = int(math.floor(s + 1e-9))
                w1 = s - k0
                if k == k0 and w1 < 1e-9:
                    d_at[:, j], rel_at[:, j] = d, rel
                elif k == k0 + 1 and prev_rel is not None:
                    r = (1 - w1) * prev_rel + w1 * rel
                    rel_at[:, j] = r
                    d_at[:, j] = np.linalg.norm(r, axis=1)
            hit = np.nonzero(grid_k == k)[0]
            if hit.size:
                d_grid[:, hit[0]] = d
            prev_rel = rel
            if tr is not None and (k % trace_every == 0 or k == nsteps):
                spring_f = np.where(sl < L_free, k_spring * (L_free - sl), 0.0)
                riser_len = ten_len[:, trz]
                taut = riser_len > L_riser
                f_damp = diag[:, OUT["riser_damping_force_n"]]
                riser_t = np.where(taut, k_riser * (riser_len - L_riser) + f_damp, 0.0)
                tr.add(
                    t - t_rel0,
                    booster_pos=xpos[:, ib],
                    booster_quat=kin.xquat[:, ib],
                    payload_pos=xpos[:, ip],
                    payload_quat=kin.xquat[:, ip],
                    chute_pos=xpos[:, ic],
                    riser_attach=site[:, sid["payload_riser_attach"]],
                    **{
                        f"{b}_vel": diag[:, OUT[f"vel_{b}_x"] : OUT[f"vel_{b}_z"] + 1]
                        for b in ("booster", "payload", "chute")
                    },
                    **{name: diag[:, OUT[col]] for name, col in TRACE_FROM_FORCE_PASS.items()},
                    d_rel=d,
                    rel_pos=rel,
                    clearance=clear,
                    spring_force=spring_f,
                    riser_tension=riser_t,
                    phase=diag[:, OUT["phase"]].astype(np.int64),
                    released=released,
                    ejected=ejected,
                )
            if k == nsteps:
                break

            # ---------------------------------------------------- step
            live = np.nonzero(~failed)[0]
            if live.size == 0:
                break
            qvel_before[:] = qvel
            errors = sim.step(None if live.size == n else live)
            finite, new_warning = _after_step(
                qpos, qvel, qvel_before, dt, acc_prev, warn, warn_prev, failed, warned
            )
            for i, msg in errors.items():
                failed[i], fail_reason[i], fail_time[i] = True, f"{FAIL_ERROR}: {msg}", t
                warned[i] = False  # the error is the reason
            if not finite or new_warning:  # the compiled screen tripped: find the worlds
                sane = (
                    (np.abs(qpos) <= MAX_STATE).all(axis=1)
                    & (np.abs(qvel) <= MAX_STATE).all(axis=1)
                    & (np.abs(acc_prev) <= MAX_STATE).all(axis=1)
                )
                bad = ~failed & ~sane
                for i in np.nonzero(bad | warned)[0]:
                    failed[i] = True
                    fail_time[i] = t + dt
                    if bad[i]:
                        fail_reason[i] = FAIL_NONFINITE
                    else:
                        kinds = [
                            mujoco.mjtWarning(j).name
                            for j in range(warn.shape[1])
                            if warn[i, j, 0] > 0
                        ]
                        fail_reason[i] = f"{FAIL_WARNING}: {', '.join(kinds)}"
            if step_callback is not None:
                step_callback(k + 1, nsteps)

        for arr in (d_at, d_grid, min_clear, min_clear_after, stroke_end):
            arr[failed] = np.nan
        rel_at[failed] = np.nan
        return RunResult(
            analysis_times_s=np.asarray(sc.analysis.times_after_release_s),
            d_rel_m=d_at,
            rel_pos_m=rel_at,
            min_clearance_m=min_clear,
            min_clearance_time_s=min_clear_t,
            min_clearance_after_stroke_m=min_clear_after,
            recontact=recontact,
            stroke_end_s=stroke_end,
            line_stretch_s=t_ls - t_release,
            mach_at_sep=mach_sep,
            payload_axial_n_at_sep=axial_sep,
            grid_t_s=grid_t,
            d_rel_grid_m=d_grid,
            failed=failed,
            fail_reason=fail_reason,
            fail_time_s=fail_time,
            model_values=model_values,
            sensor_world_steps=sensor_world_steps,
            contact_world_steps=contact_world_steps,
            trace=tr,
        )


def simulate(sc: Scenario, *, trace: bool = True, nthread: int = 1) -> RunResult:
    """The nominal run: a batch of one through the same engine."""
    return Engine(sc, 1, nthread=nthread).run(trace=trace)
