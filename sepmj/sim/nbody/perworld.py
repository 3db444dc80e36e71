"""Which numeric paths of a vehicle scenario vary between worlds.

The vehicle engine reads a path per world (an override, a dispersion) only if
it is the start state or one of `PER_WORLD`'s fields; any other is read from the
scenario alone, so varying it is refused (`check_per_world`) rather than left the
same in every world.
"""

from __future__ import annotations

from sepmj.core.errors import SepmjError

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
    "thrusters": frozenset(("start_time_s", "scale", "level_n", "isp_s", "propellant_kg")),
    "joints": frozenset(
        (
            "torque_n_m",
            "engage_time_s",
            "release_time_s",
            "stiffness_n_m_rad",
            "free_angle_deg",
            "damping_n_m_s_rad",
        )
    ),  # fmt: skip
    "welds": frozenset(("release_time_s", "covered_ca_factor")),
    "wakes": frozenset(("beta", "virtual_origin_diameters", "min_q_ratio")),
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
    # a pair's safe distance: what its outcome (t_reach_safe, unsafe) is judged against
    "pairs": frozenset(("safe_distance_m",)),
}
# The single sections' fields read per world: the analysis' safe distance (each
# pair without its own measures against it, world by world).
PER_WORLD_SINGLE = frozenset(("analysis.safe_distance_m",))


def check_per_world(paths) -> None:
    """SepmjError for the first path that cannot vary between worlds: one that
    changes the geometry, or one the engine reads from the scenario alone."""
    for p in paths:
        if ".geometry." in p or ".placement." in p or p.startswith("sites.") or ".x_cg_m" in p:
            raise SepmjError(f"'{p}' changes the geometry: it cannot vary between worlds")
        if not varies_per_world(p):  # it would be read from the scenario, silently
            raise SepmjError(
                f"'{p}' is the same in every world of the vehicle engine: it cannot vary "
                "between worlds (a dispersion); what can: separation.*, geodetic.*, "
                "analysis.safe_distance_m, and per body, spring, thruster, joint, weld, "
                "parachute, wake and pair: "
                + "; ".join(f"{k}.NAME.{{{','.join(sorted(v))}}}" for k, v in PER_WORLD.items())
            )


def varies_per_world(path: str) -> bool:
    """Whether the engine takes a numeric path's value per world (an override, a
    dispersion): the start state ([separation], or [geodetic] on the WGS-84
    Earth), the analysis' safe distance and the `PER_WORLD` fields."""
    parts = path.split(".")
    if parts[0] in ("separation", "geodetic") or path in PER_WORLD_SINGLE:
        return True
    return len(parts) >= 3 and ".".join(parts[2:]) in PER_WORLD.get(parts[0], ())
