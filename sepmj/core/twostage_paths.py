"""The two-stage form's paths against a vehicle's (`sepmj.core.twostage`):
`PATHS` maps a vehicle's dispersed paths to the two-stage ones `lower` writes;
`vehicle_path` goes back, for a change made to the two-stage form in Python
(`sepmj.check`).
"""

from __future__ import annotations

from sepmj.core.vschema import VehicleScenario

# Vehicle path ({name} placeholders filled in by `vehicle_to_two_stage`) -> two-stage path.
PATHS = (
    ("bodies.booster.", "booster.", ("mass_kg", "x_cg_m", "ixx_kg_m2", "iyy_kg_m2", "izz_kg_m2")),
    ("bodies.payload.", "payload.", ("mass_kg", "x_cg_m", "ixx_kg_m2", "iyy_kg_m2", "izz_kg_m2")),
    ("bodies.booster.aero.", "aero.booster.", ("ref_area_m2", "ref_length_m", "ca_scale")),
    ("bodies.payload.aero.", "aero.payload.", ("ref_area_m2", "ref_length_m", "ca_scale")),
    ("bodies.{chute}.", "parachute.", ("mass_kg",)),
    ("springs.{spring}.", "spring.", ("stiffness_n_m", "compression_m")),
    (
        "thrusters.{thruster}.",
        "thrust.",
        ("level_n", "tail_off_start_s", "tail_off_time_constant_s", "cutoff_time_s"),
    ),  # fmt: skip
    (
        "parachutes.{parachute}.",
        "parachute.",
        (
            "mortar_speed_m_s",
            "bag_cd_s_m2",
            "reefed_cd_s_m2",
            "full_cd_s_m2",
            "cd_s_scale",
            "reefed_fill_time_s",
            "full_fill_time_s",
            "fill_exponent",
            "riser_length_m",
            "riser_stiffness_n_m",
            "riser_damping_ratio",
        ),
    ),  # fmt: skip
)


# Vehicle paths that say the same as their two-stage ones only when the payload
# is given with its parachute inside (`in_carrier_mass`): otherwise the stage's
# mass properties are the structure's and the parachute's combined, and a
# dispersion of either (a percentage of its own nominal) has no counterpart.
CARRIED = ("bodies.payload.", "bodies.{chute}.")


def vehicle_to_two_stage(names: dict[str, str], in_carrier_mass: bool) -> dict[str, str]:
    """Vehicle path -> two-stage path of every `PATHS` entry, with the vehicle's
    names ("chute", "spring", "thruster", "parachute") filled in."""
    out = {}
    carried = tuple(c.format(**names) for c in CARRIED)
    for v, p, fields in PATHS:
        v = v.format(**names)
        if not in_carrier_mass and v.startswith(carried) and ".aero." not in v:
            continue
        out.update({v + f: p + f for f in fields})
    return out


def two_stage_path(path: str, mapping: dict[str, str], pair: str) -> str | None:
    """The two-stage path of a vehicle's dispersed or correlated path, or None."""
    if path in mapping:
        return mapping[path]
    if path.startswith(("separation.", "analysis.")) and path != "analysis.safe_distance_m":
        return path
    if path in (f"pairs.{pair}.safe_distance_m", "analysis.safe_distance_m"):
        return "analysis.safe_distance_m"
    return None


# The two-stage paths that a vehicle's own paths say the same of, by prefix (the
# inverse of `lower`); None: no counterpart (the clock's origin, the wake's
# switches and numbers, which the vehicle says as [[wakes]], the MJCF).
# `vehicle_path` fills in the names.
_BACK = (
    ("parachute.launch_clock_at_release_s", None),
    ("parachute.reefed_start_launch_s", "parachutes.{parachute}.eject_time_s"),
    ("parachute.full_start_launch_s", "parachutes.{parachute}.disreef_time_s"),
    ("parachute.mass_kg", "bodies.{chute}.mass_kg"),
    ("parachute.", "parachutes.{parachute}."),
    ("clamp.release_time_s", "welds.{weld}.release_time_s"),
    ("clamp.booster_ca_factor_clamped", "welds.{weld}.covered_ca_factor"),
    ("clamp.", None),
    ("aero.wake", None),
    ("aero.booster.", "bodies.booster.aero."),
    ("aero.payload.", "bodies.payload.aero."),
    ("booster.", "bodies.booster."),
    ("payload.", "bodies.payload."),
    ("spring.", "springs.{spring}."),
    ("thrust.", "thrusters.{thruster}."),
    ("mjcf", None),
)
_SAME = ("separation.", "environment.", "integration.", "analysis.", "uncertainty.",
         "dispersions", "correlations", "reference", "name", "description")  # fmt: skip


def vehicle_path(path: str, sc: VehicleScenario) -> str | None:
    """The path of vehicle sc that a path of its two-stage form (`lower`) says,
    or None when the vehicle format has none for it. A payload given without
    its parachute inside (`in_carrier_mass` false) has no path for the stage's
    mass properties, which `lower` combined."""
    if path.startswith(_SAME):
        return path
    para = sc.parachutes[0]
    names = {"parachute": para.name, "chute": para.body, "weld": sc.welds[0].name,
             "spring": sc.springs[0].name, "thruster": sc.thrusters[0].name}  # fmt: skip
    for prefix, back in _BACK:
        if path.startswith(prefix):
            if back is None:
                return None
            if prefix == "payload." and not para.in_carrier_mass:
                return None
            return back.format(**names) + path[len(prefix) :]
    return None
