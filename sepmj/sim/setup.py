"""Setting up a batch: per-world parameters, model values, the initial state.

Per-world numbers reach the simulation two ways: model fields (masses,
inertias, spring and riser stiffness and length) through `Batch.expand`, read
back afterwards; every other float of the scenario as an (N,) array in a
batched copy of the Scenario tree (`batched_scenario`).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from scipy.spatial.transform import Rotation

from sepmj.core.errors import SepmjError
from sepmj.core.schema import Scenario, get_path, replace_path, scalar_paths
from sepmj.physics import atmosphere, earth, wind
from sepmj.sim import stepforces
from sepmj.sim.model import PayloadSplit, Vehicle, split_payload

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


def col(x: np.ndarray) -> np.ndarray:
    return x[:, None]


def rotmat(gamma: np.ndarray, psi: np.ndarray) -> np.ndarray:
    """Body-to-world rotation with x along (gamma, psi) and zero roll. (N, 3, 3)."""
    return Rotation.from_euler("ZY", np.stack([psi, -gamma], axis=1)).as_matrix()


def atmosphere_of(sc: Scenario, alt_m: np.ndarray) -> atmosphere.Atmosphere:
    """The scenario's atmosphere at alt_m (N,), m."""
    env = sc.environment
    if env.atmosphere_model == "constant":
        return atmosphere.isa_constant(
            alt_m,
            density_kg_m3=env.constant_density_kg_m3,
            temperature_k=env.constant_temperature_k,
        )
    return atmosphere.us76(alt_m)


def environment(sc: Scenario) -> tuple[tuple, stepforces.Environment]:
    """The wind table (altitude_m, speed_m_s, direction_from_deg) and the force
    pass's environment switches and tables of scenario sc."""
    env = sc.environment
    wk = sc.aero.wake
    w = env.wind_profile
    wind_tab = (
        np.asarray(w.altitude_m),
        np.asarray(w.speed_m_s),
        np.asarray(w.direction_from_deg),
    )
    env_k = stepforces.Environment(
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
        wind_tab=np.ascontiguousarray(wind.wind_table(*wind_tab, env.azimuth_deg)),
        wake=np.array(
            [
                wk.enabled,
                wk.booster_behind_payload,
                wk.booster_behind_chute,
                wk.chute_behind_payload,
            ],
            dtype=np.int64,
        ),
        wake_tab=np.ascontiguousarray(
            np.stack([np.asarray(wk.mach, dtype=float), np.asarray(wk.spread_factor, dtype=float)])
        ),
    )
    return wind_tab, env_k


def apply_model_values(
    b, vehicle: Vehicle, sc: Scenario, p: Scenario, overrides: Mapping[str, np.ndarray]
) -> dict[str, np.ndarray]:
    """Write per-world model fields into the sim b, and read every one back.

    Args:
        b: a `sims.BatchSim` or `sims.LoopSim` of N worlds.
        vehicle: the compiled vehicle; sc: its scenario; p: the batched scenario.
        overrides: the per-world model paths (MODEL_PATHS) given, -> (N,) values.
    """
    v, n = vehicle, len(p.booster.mass_kg)
    ib, ip, ic = (v.body[k] for k in ("booster", "payload", "chute"))
    ts, tr = v.tendon["spring"], v.tendon["riser"]
    ov = overrides
    if any(k.startswith(("booster.", "payload.", "parachute.mass")) for k in ov):
        mass = b.field("body_mass")
        inertia = b.field("body_inertia")
        ipos = b.field("body_ipos")
        mass[:, ib] = p.booster.mass_kg
        inertia[:, ib] = np.stack(
            [p.booster.ixx_kg_m2, p.booster.iyy_kg_m2, p.booster.izz_kg_m2], axis=1
        )
        for i in range(n):
            s = split(vehicle, i, p.payload.mass_kg, p.payload, p.parachute.mass_kg)
            mass[i, ip] = s.struct_mass_kg
            ipos[i, ip] = (s.struct_com_x_m, 0.0, 0.0)
            inertia[i, ip] = s.struct_inertia_kg_m2
        mass[:, ic] = p.parachute.mass_kg
    if "spring.stiffness_n_m" in ov or "parachute.riser_stiffness_n_m" in ov:
        k = b.field("tendon_stiffness")
        k[:, ts] = p.spring.stiffness_n_m
        k[:, tr] = p.parachute.riser_stiffness_n_m
    if "spring.compression_m" in ov or "parachute.riser_length_m" in ov:
        ls = b.field("tendon_lengthspring")
        clamped = v.spring_free_length_m - sc.spring.compression_m
        ls[:, ts, 0] = clamped + p.spring.compression_m
        ls[:, tr, 1] = p.parachute.riser_length_m
    b.set_const()
    return model_values(b, vehicle, sc)


def split(vehicle: Vehicle, i: int, mass_kg, inertia, chute_kg) -> PayloadSplit:
    """World i's payload structure, the stage less its stowed parachute.

    Args:
        mass_kg, chute_kg: (N,) kg.
        inertia: anything with (N,) ixx/iyy/izz_kg_m2, or an (N, 3) array, kg m^2
            about the stage CG.
    """
    if isinstance(inertia, np.ndarray):
        ii = tuple(float(x) for x in inertia[i])
    else:
        ii = (
            float(inertia.ixx_kg_m2[i]),
            float(inertia.iyy_kg_m2[i]),
            float(inertia.izz_kg_m2[i]),
        )
    return split_payload(float(mass_kg[i]), ii, float(chute_kg[i]), vehicle.stowage_x_m)


def _stage_inertia(model_values: dict[str, np.ndarray]) -> np.ndarray:
    return np.stack([model_values[f"payload.{a}_kg_m2"] for a in ("ixx", "iyy", "izz")], axis=1)


def stow(b, vehicle: Vehicle, model_values: dict[str, np.ndarray]) -> None:
    """Carry the stowed parachute in the payload body, every world.

    The payload body takes the whole stage's mass, inertia and CG (its frame
    origin); the chute's point mass stays out of the dynamics (no force on it)
    and rides at the stowage point: no constraint to solve.
    """
    ip = vehicle.body["payload"]
    b.field("body_mass")[:, ip] = model_values["payload.mass_kg"]
    b.field("body_ipos")[:, ip] = 0.0
    b.field("body_inertia")[:, ip] = _stage_inertia(model_values)
    b.set_const()


def unstow(b, vehicle: Vehicle, model_values: dict[str, np.ndarray], ids: np.ndarray) -> None:
    """Bag ejection's model change in worlds ids: back to the compiled split."""
    ip = vehicle.body["payload"]
    inertia = _stage_inertia(model_values)
    mass, ipos, inert = b.field("body_mass"), b.field("body_ipos"), b.field("body_inertia")
    for i in ids:
        sp = split(
            vehicle, i, model_values["payload.mass_kg"], inertia, model_values["parachute.mass_kg"]
        )
        mass[i, ip] = sp.struct_mass_kg
        ipos[i, ip] = (sp.struct_com_x_m, 0.0, 0.0)
        inert[i, ip] = sp.struct_inertia_kg_m2
    b.set_const()


def model_values(b, vehicle: Vehicle, sc: Scenario) -> dict[str, np.ndarray]:
    """Per-world parameter values as the compiled models hold them. (N,) each."""
    v = vehicle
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
    clamped = v.spring_free_length_m - sc.spring.compression_m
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


def bounding_radii(vehicle: Vehicle) -> float:
    """Booster plus payload radius about their frame origins, m.

    Clearance >= d_rel - r_sum by the triangle inequality, d_rel measured
    between the frame origins.
    """
    m, v = vehicle.model, vehicle
    r = 0.0
    for name in ("booster", "payload"):
        b = v.body[name]
        sel = np.nonzero((m.geom_bodyid == b) & (m.geom_contype | m.geom_conaffinity > 0))[0]
        r += float(np.max(np.linalg.norm(m.geom_pos[sel], axis=1) + m.geom_rbound[sel]))
    return r


def initial_state(
    qpos: np.ndarray,
    qvel: np.ndarray,
    vehicle: Vehicle,
    sc: Scenario,
    p: Scenario,
    wind_tab: tuple,
) -> None:
    """Place the clamped stack at the separation state, every world, in place.

    Args:
        qpos, qvel: (N, nq), (N, nv) the sim's state.
        vehicle: the compiled vehicle; sc: its scenario; p: the batched scenario.
        wind_tab: the wind profile (altitude_m, speed_m_s, direction_from_deg).
    """
    v, s = vehicle, p.separation
    gamma = np.radians(s.flight_path_angle_deg)
    psi = np.radians(s.heading_deg)
    e_v = np.stack(
        [np.cos(gamma) * np.cos(psi), np.cos(gamma) * np.sin(psi), np.sin(gamma)], axis=1
    )
    rot = rotmat(gamma + np.radians(s.angle_of_attack_deg), psi - np.radians(s.sideslip_deg))
    p0 = np.stack([s.downrange_m, s.crossrange_m, s.altitude_m], axis=1)
    sound = atmosphere_of(sc, s.altitude_m).speed_of_sound_m_s
    v_air = col(s.mach * sound) * e_v
    env = sc.environment
    w = wind.wind_velocity(s.altitude_m, *wind_tab, env.azimuth_deg) if env.wind else 0.0
    v0 = v_air + w
    om_b = np.radians(np.stack([s.roll_rate_deg_s, s.pitch_rate_deg_s, s.yaw_rate_deg_s], axis=1))
    om_w = np.einsum("nij,nj->ni", rot, om_b)
    local = v.qpos0_pos  # (3, 3): booster, payload, chute at qpos0
    mb, mp = p.booster.mass_kg, p.payload.mass_kg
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


def force_inputs(
    vehicle: Vehicle, p: Scenario, model_values: dict[str, np.ndarray]
) -> tuple[np.ndarray, np.ndarray]:
    """The force pass's per-world parameters and model ids.

    Args:
        vehicle: the compiled vehicle; p: the batched scenario.
        model_values: path -> (N,) values read back from the compiled models.

    Returns:
        params (N, len(stepforces.PARAM_COLUMNS)) and idx (len(IDX_NAMES),) int64.
    """
    v, n = vehicle, len(p.booster.mass_kg)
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
            "riser_damping_n_s_m": 2.0 * p.parachute.riser_damping_ratio * np.sqrt(k_riser * m_c),
            "riser_stiffness_n_m": k_riser,
            "riser_length_m": model_values["parachute.riser_length_m"],
            "wake_beta": p.aero.wake.beta,
            "wake_virtual_origin_diameters": p.aero.wake.virtual_origin_diameters,
            "wake_min_q_ratio": p.aero.wake.min_q_ratio,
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
