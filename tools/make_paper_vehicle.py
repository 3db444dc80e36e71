"""Write the paper case in the vehicle format: `sepmj/scenarios/paper-vehicle.toml`,
and the `wake` and `wake-spring` cases: `wake-vehicle.toml`, `wake-spring-vehicle.toml`.

Every number comes from `sepmj/scenarios/paper.toml` (`wake.toml`,
`wake-spring.toml`) and `mjcf/vehicle.xml` (the packaged paper case), translated
once, here:

* booster and payload as 6-DOF bodies on the MJCF's airframe (read from it by
  `sepmj.core.twostage.airframe`: 0.35 m cylinders of 2.0 m and 4.5 m, four
  0.30 x 0.20 m fins, a 0.60 m elliptic nose dome, 2 mm apart), their
  aerodynamic tables, moments about the forward end;
* the payload's mass properties as the paper gives them, with the stowed
  parachute inside (`in_carrier_mass`), and the parachute as a 3-DOF canopy body
  pinned at the stowage station;
* the clamp as a weld released at release_time_s, the booster's clamped C_A
  factor as its covered face; the spring between the MJCF's seats; the residual
  thrust as a thruster with the exponential law;
* [aero.wake]'s switches as [[wakes]] (payload-booster, chute-booster,
  payload-chute), each with [aero.wake]'s parameters;
* the parachute's times on the run's clock (the launch clock less 4.9 s);
* the paper's uncertainty, dispersions (on the vehicle's paths) and reference
  values, as paper.toml states them.

The vehicle is inside the two-stage engine (`sepmj.core.twostage.lower`), so
`sepmj` flies paper-vehicle there: bit for bit the paper case
(tests/test_paper_vehicle.py); with integration.engine = "general" the general
engine flies it. The wake files say integration.engine = "general": the general
engine flies them (tests/test_vehicle_wake.py compares them with the two-stage
engine's wake and wake-spring).

    python tools/make_paper_vehicle.py [--check]

--check exits 1 if a packaged file differs from what this writes.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from sepmj.core import scenario, twostage  # noqa: E402

SCENARIOS = ROOT / "sepmj" / "scenarios"
# the paper-format source -> the vehicle file written from it
SOURCES = {"paper": "paper-vehicle", "wake": "wake-vehicle", "wake-spring": "wake-spring-vehicle"}
OUT = SCENARIOS / "paper-vehicle.toml"
PAPER = SCENARIOS / "paper.toml"
# [aero.wake]'s switches -> (leader, follower)
WAKES = {
    "booster_behind_payload": ("payload", "booster"),
    "booster_behind_chute": ("chute", "booster"),
    "chute_behind_payload": ("payload", "chute"),
}
# paper path -> the vehicle's (the inverse of `twostage.PATHS` for this vehicle)
DISPERSED = {
    "thrust.level_n": "thrusters.residual.level_n",
    "aero.booster.ca_scale": "bodies.booster.aero.ca_scale",
    "aero.payload.ca_scale": "bodies.payload.aero.ca_scale",
    "spring.stiffness_n_m": "springs.spring.stiffness_n_m",
    "parachute.cd_s_scale": "parachutes.parachute.cd_s_scale",
    "analysis.safe_distance_m": "analysis.safe_distance_m",
}


def _n(x: float) -> str:
    """A number as TOML, exactly (the shortest text that reads back the same float)."""
    return repr(float(x))


def _row(v) -> str:
    return "[" + ", ".join(_n(x) for x in v) + "]"


def _table(v) -> str:
    return "[\n" + "".join(f"    {_row(r)},\n" for r in v) + "]"


def _aero(a) -> list[str]:
    out = [
        "[bodies.aero]",
        f"ref_area_m2 = {_n(a.ref_area_m2)}",
        f"ref_length_m = {_n(a.ref_length_m)}",
        f"moment_ref_m = {_n(a.moment_ref_m)}",
        f"ca_scale = {_n(a.ca_scale)}",
        f"mach = {_row(a.mach)}",
        f"alpha_deg = {_row(a.alpha_deg)}",
    ]
    out += [f"{k} = {_table(getattr(a, k))}" for k in ("ca", "cn", "cm")]
    out += [f"{k} = {_row(getattr(a, k))}" for k in ("cmq", "clp", "cl0")]
    return out


def _tail(source: str) -> list[str]:
    """The source's [uncertainty], dispersions and [reference] as written there,
    each dispersion's path the vehicle's."""
    text = (SCENARIOS / f"{source}.toml").read_text()
    lines = text[text.index("[uncertainty]") :].rstrip("\n").split("\n")
    out = []
    for line in lines:
        if line.startswith("path = "):
            path = line.split('"')[1]
            line = f'path = "{DISPERSED[path]}"'
        out.append(line)
    return out


def _wakes(w) -> list[str]:
    """[aero.wake] as [[wakes]] entries (none when it is off)."""
    if not w.enabled:
        return []
    out = []
    for key, (lead, foll) in WAKES.items():
        if getattr(w, key):
            out += [
                f'[[wakes]]                    # [aero.wake] {key}\nleader = "{lead}"',
                f'follower = "{foll}"',
                f"beta = {_n(w.beta)}",
                f"virtual_origin_diameters = {_n(w.virtual_origin_diameters)}",
                f"min_q_ratio = {_n(w.min_q_ratio)}",
                f"mach = {_row(w.mach)}",
                f"spread_factor = {_row(w.spread_factor)}",
            ]
    return ["", *out]


def _windows(windows) -> list[str]:
    """analysis.clearance_windows_s, when the source declares any."""
    return [f"clearance_windows_s = [{', '.join(_row(w) for w in windows)}]"] if windows else []


def _header(source: str, name: str) -> list[str]:
    if source == "paper":
        return [
            "# sepmj vehicle scenario: the seed paper's case, written in the vehicle format.",
            "#",
            "# Generated by tools/make_paper_vehicle.py from sepmj/scenarios/paper.toml and",
            "# mjcf/vehicle.xml (see that tool for each translation); do not edit by hand.",
            "# Its numbers, sources and reference values are paper.toml's (see the comments",
            "# there). It is inside the two-stage engine (sepmj.core.twostage), which flies it",
            "# bit for bit as the paper case; --set integration.engine=general flies it on",
            "# the general engine (tests/test_paper_vehicle.py).",
        ]
    return [
        f"# sepmj vehicle scenario: the `{source}` case, written in the vehicle format.",
        "#",
        f"# Generated by tools/make_paper_vehicle.py from sepmj/scenarios/{source}.toml and",
        "# mjcf/vehicle.xml (see that tool for each translation); do not edit by hand.",
        f"# Its numbers and sources are {source}.toml's (see the comments there). The wake is",
        "# the [[wakes]] below, the booster's clamped C_A factor the clamp's covered face.",
        '# The general engine flies it (integration.engine = "general"); --set',
        "# integration.engine=auto gives it to the two-stage engine, which flies it as",
        f"# {source}.toml (tests/test_vehicle_wake.py).",
    ]


def text(source: str = "paper") -> str:
    name = SOURCES[source]
    sc = scenario.load(source)
    b, p, pc, th = sc.booster, sc.payload, sc.parachute, sc.thrust
    a = twostage.airframe()
    site = {k: v[1] for k, v in a.sites.items()}
    clock = pc.launch_clock_at_release_s
    e, sep = sc.environment, sc.separation
    lines = [
        *_header(source, name),
        "",
        f'name = "{name}"',
        f'description = "{sc.description}, in the vehicle format"',
        "",
        "[[bodies]]",
        'name = "booster"',
        f"mass_kg = {_n(b.mass_kg)}",
        f"x_cg_m = {_n(b.x_cg_m)}",
        f"ixx_kg_m2 = {_n(b.ixx_kg_m2)}",
        f"iyy_kg_m2 = {_n(b.iyy_kg_m2)}",
        f"izz_kg_m2 = {_n(b.izz_kg_m2)}",
        "[bodies.geometry]",
        f"length_m = {_n(a.booster_length_m)}",
        f"diameter_m = {_n(a.diameter_m)}",
        f"fins = {a.fins}",
        f"fin_span_m = {_n(a.fin_span_m)}",
        f"fin_chord_m = {_n(a.fin_chord_m)}",
        "rgba = [0.85, 0.45, 0.2, 1.0]",
        "[bodies.placement]",
        f"x_m = {_n(-(a.payload_length_m + a.gap_m))}",
        *_aero(sc.aero.booster),
        "",
        "[[bodies]]",
        'name = "payload"                # with the stowed parachute (in_carrier_mass)',
        f"mass_kg = {_n(p.mass_kg)}",
        f"x_cg_m = {_n(p.x_cg_m)}",
        f"ixx_kg_m2 = {_n(p.ixx_kg_m2)}",
        f"iyy_kg_m2 = {_n(p.iyy_kg_m2)}",
        f"izz_kg_m2 = {_n(p.izz_kg_m2)}",
        "[bodies.geometry]",
        f"length_m = {_n(a.payload_length_m)}",
        f"diameter_m = {_n(a.diameter_m)}",
        'nose = "ellipsoid"',
        f"nose_length_m = {_n(a.nose_length_m)}",
        "rgba = [0.25, 0.45, 0.85, 1.0]",
        *_aero(sc.aero.payload),
        "",
        "[[bodies]]",
        'name = "chute"',
        "dof = 3",
        f"mass_kg = {_n(pc.mass_kg)}",
        "[bodies.geometry]",
        'shape = "sphere"',
        "length_m = 0.24",
        "diameter_m = 0.24",
        "collision = false",
        "rgba = [1.0, 0.85, 0.1, 1.0]",
        "",
        *[
            f'[[sites]]\nname = "{k}"\nbody = "{k.split("_")[0]}"\nx_m = {_n(site[k])}'
            for k in (
                "booster_spring_seat",
                "payload_spring_seat",
                "payload_chute_stowage",
                "payload_riser_attach",
            )
        ],  # fmt: skip
        "",
        '[[welds]]\nname = "clamp"\nbody_a = "booster"\nbody_b = "payload"',
        f"release_time_s = {_n(sc.clamp.release_time_s)}",
        'covered_body = "booster"      # its forward face, covered by the payload while clamped',
        f"covered_ca_factor = {_n(sc.clamp.booster_ca_factor_clamped)}",
        '[[springs]]\nname = "spring"\nsite_a = "booster_spring_seat"',
        'site_b = "payload_spring_seat"',
        f"stiffness_n_m = {_n(sc.spring.stiffness_n_m)}",
        f"compression_m = {_n(sc.spring.compression_m)}",
        '[[thrusters]]\nname = "residual"\nbody = "booster"\nsite = "booster_base"',
        "direction = [1.0, 0.0, 0.0]",
        f"level_n = {_n(th.level_n)}",
        f"tail_off_start_s = {_n(th.tail_off_start_s)}",
        f"tail_off_time_constant_s = {_n(th.tail_off_time_constant_s)}",
        f"cutoff_time_s = {_n(th.cutoff_time_s)}",
        "",
        '[[parachutes]]\nname = "parachute"\nbody = "chute"\ncarrier = "payload"',
        'stowage_site = "payload_chute_stowage"\nattach_site = "payload_riser_attach"',
        "in_carrier_mass = true",
        f"eject_time_s = {pc.reefed_start_launch_s - clock:.12g}",
        f"mortar_speed_m_s = {_n(pc.mortar_speed_m_s)}",
        f"bag_cd_s_m2 = {_n(pc.bag_cd_s_m2)}",
        f"reefed_cd_s_m2 = {_n(pc.reefed_cd_s_m2)}",
        f"full_cd_s_m2 = {_n(pc.full_cd_s_m2)}",
        f"disreef_time_s = {pc.full_start_launch_s - clock:.12g}",
        f"reefed_fill_time_s = {_n(pc.reefed_fill_time_s)}",
        f"full_fill_time_s = {_n(pc.full_fill_time_s)}",
        f"fill_exponent = {_n(pc.fill_exponent)}",
        f"cd_s_scale = {_n(pc.cd_s_scale)}",
        f"riser_length_m = {_n(pc.riser_length_m)}",
        f"riser_stiffness_n_m = {_n(pc.riser_stiffness_n_m)}",
        f"riser_damping_ratio = {_n(pc.riser_damping_ratio)}",
        "",
        '[[pairs]]\na = "booster"\nb = "payload"',
        "# the paper's d_rel: from the stage's CG with its parachute stowed (its Table 2)",
        'd_rel_reference = "with_stowed"',
        *_wakes(sc.aero.wake),
        "",
        "[separation]",
        *[
            f"{k} = {_n(getattr(sep, k))}"
            for k in (
                "mach",
                "altitude_m",
                "flight_path_angle_deg",
                "heading_deg",
                "downrange_m",
                "crossrange_m",
                "angle_of_attack_deg",
                "sideslip_deg",
                "roll_rate_deg_s",
                "pitch_rate_deg_s",
                "yaw_rate_deg_s",
            )
        ],  # fmt: skip
        "",
        "[environment]",
        *[
            f"{k} = {str(getattr(e, k)).lower()}"
            for k in ("atmosphere", "gravity", "earth_rotation", "wind")
        ],  # fmt: skip
        f"latitude_deg = {_n(e.latitude_deg)}",
        f"azimuth_deg = {_n(e.azimuth_deg)}",
        "[environment.wind_profile]",
        f"altitude_m = {_row(e.wind_profile.altitude_m)}",
        f"speed_m_s = {_row(e.wind_profile.speed_m_s)}",
        f"direction_from_deg = {_row(e.wind_profile.direction_from_deg)}",
        "",
        "[integration]",
        f"timestep_s = {_n(sc.integration.timestep_s)}",
        f'integrator = "{sc.integration.integrator}"',
        *(['engine = "general"'] if source != "paper" else []),
        "",
        "[analysis]",
        f"times_after_release_s = {_row(sc.analysis.times_after_release_s)}",
        f"end_after_release_s = {_n(sc.analysis.end_after_release_s)}",
        f"safe_distance_m = {_n(sc.analysis.safe_distance_m)}",
        f"trace_interval_s = {_n(sc.analysis.trace_interval_s)}",
        f"recontact_threshold_m = {_n(sc.analysis.recontact_threshold_m)}",
        *_windows(sc.analysis.clearance_windows_s),
        "",
        *_tail(source),
    ]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true")
    a = ap.parse_args(argv)
    bad = 0
    for source, name in SOURCES.items():
        out, t = SCENARIOS / f"{name}.toml", text(source)
        if a.check:
            same = out.is_file() and out.read_text() == t
            print("identical" if same else f"{out} differs from what the tool writes")
            bad += not same
            continue
        out.write_text(t)
        print(f"wrote {out}")
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
