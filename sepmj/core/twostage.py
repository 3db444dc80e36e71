"""Which engine flies a vehicle scenario, and the two-stage engine's form of it.

sepmj has two engines (`docs/explanation/architecture.md`):

* the general one (`sepmj.sim.nbody`) flies any vehicle;
* the two-stage one (`sepmj.sim.engine`) flies a booster, a payload and a
  parachute on the airframe of `mjcf/vehicle.xml`: the paper case. Its
  velocity reading is second order (leapfrog), the general one's first, and it
  is what every figure of the paper case was checked with.

A vehicle that the two-stage engine can fly exactly (`lower`) is flown by it,
unless its `integration.engine` says "general": a vehicle written in the vehicle
format then gives the same numbers, bit for bit, as the same vehicle in the
booster / payload format. `lower` returns the booster / payload `Scenario`, or
the reason the vehicle is outside the two-stage engine, which `sepmj check`
prints.

What the two-stage engine flies (each is a reason when it fails):

* two 6-DOF bodies named booster and payload, on the MJCF's airframe (their
  lengths, diameter, nose, fins, the 2 mm gap and the sites, within
  AIRFRAME_TOL_M), with aerodynamic tables about their forward ends, and one
  3-DOF parachute body;
* one weld between them; one spring between the MJCF's spring seats; one
  thruster on the booster's base along its axis with the exponential law from
  t = 0; one parachute carried by the payload, stowed and attached at the MJCF's
  sites, its mortar aft along the axis; one pair, booster-payload, its safe
  distance on d_rel;
* the flat Earth, and dispersions only of paths with a two-stage counterpart
  (`PATHS`).
"""

from __future__ import annotations

import dataclasses
import xml.etree.ElementTree as ET
from functools import cache

from sepmj.core.paths import mjcf_dir
from sepmj.core.schema import (
    Aero,
    AeroSet,
    Clamp,
    Scenario,
    Stage,
    Thrust,
)
from sepmj.core.schema import Parachute as PaperParachute
from sepmj.core.schema import Spring as PaperSpring
from sepmj.core.vschema import Body, VehicleScenario
from sepmj.core.vvalidate import default_sites

ENGINES = ("auto", "general", "two-stage")
# The two-stage engine's airframe is mjcf/vehicle.xml's; a vehicle's geometry is
# that airframe when every dimension agrees to 1 nm (decimal numbers in two files
# differ by round-off only, far below this).
AIRFRAME_TOL_M = 1e-9
TWO_STAGE_MJCF = "vehicle.xml"
BOOSTER, PAYLOAD = "booster", "payload"


@dataclasses.dataclass(frozen=True)
class Airframe:
    """The two-stage airframe of `mjcf/vehicle.xml`, in the vehicle format's
    terms: stations aft of each body's forward end, m.

    Attributes:
        booster_length_m, payload_length_m, diameter_m: the stages' cylinders.
        nose_length_m: the payload's elliptic nose dome.
        fins, fin_span_m, fin_chord_m: the booster's fins at its aft end.
        gap_m: between the booster's forward face and the payload's aft face.
        sites: MJCF site name -> (body, station, y, z).
    """

    booster_length_m: float
    payload_length_m: float
    diameter_m: float
    nose_length_m: float
    fins: int
    fin_span_m: float
    fin_chord_m: float
    gap_m: float
    sites: dict


def _nums(text: str) -> list[float]:
    return [float(x) for x in text.split()]


@cache
def airframe() -> Airframe:
    """The airframe, read from the packaged MJCF once (the numbers are stated there)."""
    root = ET.parse(mjcf_dir() / TWO_STAGE_MJCF).getroot()
    custom = {n.get("name"): _nums(n.get("data"))[0] for n in root.iter("numeric")}
    geoms = {g.get("name"): g for g in root.iter("geom") if g.get("name")}
    fb = _nums(geoms["booster_body"].get("fromto"))
    dome = geoms["payload_dome"]
    fins = [g for name, g in geoms.items() if name.startswith("booster_fin_")]
    fin = _nums(fins[0].get("size"))
    x_cg = {BOOSTER: custom["booster_x_cg"], PAYLOAD: custom["payload_x_cg"]}
    sites = {}
    for body in root.iter("body"):
        name = body.get("name")
        if name in x_cg:
            for s in body.findall("site"):
                x, y, z = _nums(s.get("pos"))
                sites[s.get("name")] = (name, x_cg[name] - x, y, z)
    return Airframe(
        booster_length_m=fb[0] - fb[3],
        payload_length_m=custom["payload_length"],
        diameter_m=2 * _nums(geoms["booster_body"].get("size"))[0],
        nose_length_m=_nums(dome.get("size"))[0],
        fins=len(fins),
        fin_span_m=2 * max(fin[1], fin[2]),
        fin_chord_m=2 * fin[0],
        gap_m=custom["stage_gap"],
        # the booster's base (its aft end, the nozzle): the thrust's point
        sites=sites | {"booster_base": (BOOSTER, x_cg[BOOSTER] - fb[3], 0.0, 0.0)},
    )


def _near(a: float, b: float) -> bool:
    return abs(a - b) <= AIRFRAME_TOL_M


def _site(sc: VehicleScenario, name: str) -> tuple[str, float, float, float] | None:
    for s in sc.sites:
        if s.name == name:
            return s.body, s.x_m, s.y_m, s.z_m
    for b in sc.bodies:
        d = default_sites(b)
        if name in d:
            return (b.name, *d[name])
    return None


def _same_site(sc: VehicleScenario, name: str, mjcf_site: str) -> str | None:
    """None if the vehicle's site is the MJCF's, else the reason."""
    got, want = _site(sc, name), airframe().sites[mjcf_site]
    same = got is not None and got[0] == want[0]
    if not (same and all(_near(a, b) for a, b in zip(got[1:], want[1:], strict=True))):
        return (
            f"site '{name}' is not the two-stage airframe's {mjcf_site} "
            f"({want[0]} station {want[1]:g} m on the axis)"
        )
    return None


def _airframe_reason(sc: VehicleScenario, booster: Body, payload: Body) -> str | None:
    a = airframe()
    gb, gp = booster.geometry, payload.geometry
    if gb is None or gp is None:
        return "booster and payload need geometry"
    want_b = dict(
        shape="cylinder", nose="flat", fins=a.fins, length_m=a.booster_length_m,
        diameter_m=a.diameter_m, fin_span_m=a.fin_span_m, fin_chord_m=a.fin_chord_m,
    )  # fmt: skip
    want_p = dict(
        shape="cylinder", nose="ellipsoid", fins=0, length_m=a.payload_length_m,
        diameter_m=a.diameter_m, nose_length_m=a.nose_length_m,
    )  # fmt: skip
    for body, g, want in ((booster, gb, want_b), (payload, gp, want_p)):
        for k, v in want.items():
            got = getattr(g, k)
            if not (_near(got, v) if isinstance(v, float) else got == v):
                return (
                    f"{body.name}'s geometry.{k} = {got} is not the two-stage airframe's {v} "
                    f"(mjcf/{TWO_STAGE_MJCF})"
                )
    pb, pp = booster.placement, payload.placement
    want_x = -(a.payload_length_m + a.gap_m)
    if not (
        all(_near(v, 0.0) for v in (pp.x_m, pp.y_m, pp.z_m, pb.y_m, pb.z_m))
        and _near(pb.x_m, want_x)
        and pb.roll_deg == 0.0
        and pp.roll_deg == 0.0
    ):
        return (
            f"the stages are not placed as the two-stage airframe's (payload at 0, booster at "
            f"x = {want_x:g} m: a {a.gap_m * 1000:g} mm gap, no roll)"
        )
    if booster.y_cg_m or booster.z_cg_m or payload.y_cg_m or payload.z_cg_m:
        return "the two-stage engine's CGs are on the axis (y_cg_m = z_cg_m = 0)"
    return None


def _aero(b: Body) -> Aero | str:
    a = b.aero
    if a is None or not a.mach:
        return f"{b.name} needs an aerodynamic table"
    extras = ("ref_span_m", "ref_chord_m", "cd", "clp_const", "cmq_const", "cnr_const")
    if a.moment_ref_m != 0.0 or any(getattr(a, k) for k in extras):
        return (
            f"{b.name}'s aero has moment_ref_m or {', '.join(extras)} set: the two-stage "
            "engine's tables are about the forward end, without these terms"
        )
    base = {f.name: getattr(a, f.name) for f in dataclasses.fields(Aero)}
    return Aero(**base)


# Vehicle path ({name} placeholders filled in by `_path_map`) -> two-stage path.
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


def _path_map(names: dict[str, str]) -> dict[str, str]:
    out = {}
    for v, p, fields in PATHS:
        out.update({v.format(**names) + f: p + f for f in fields})
    return out


def _map_path(path: str, mapping: dict[str, str], pair: str) -> str | None:
    if path in mapping:
        return mapping[path]
    if path.startswith(("separation.", "analysis.")) and path != "analysis.safe_distance_m":
        return path
    if path in (f"pairs.{pair}.safe_distance_m", "analysis.safe_distance_m"):
        return "analysis.safe_distance_m"
    return None


def lower(sc: VehicleScenario) -> Scenario | str:
    """The two-stage engine's form of a vehicle (module docstring), or the reason
    it has none. The form is unvalidated: `sepmj.core.validation.validate` it."""
    if sc.environment.earth != "flat" or sc.separation is None:
        return "the two-stage engine flies the flat Earth from [separation] only"
    six = [b for b in sc.bodies if b.dof == 6]
    three = [b for b in sc.bodies if b.dof == 3]
    if sorted(b.name for b in six) != [BOOSTER, PAYLOAD] or len(three) != 1:
        return (
            "the two-stage engine flies two 6-DOF bodies named booster and payload and one "
            f"3-DOF parachute body; this vehicle has {', '.join(sc.body_names)}"
        )
    if (len(sc.welds), len(sc.springs), len(sc.thrusters), len(sc.parachutes), len(sc.pairs)) != (
        1, 1, 1, 1, 1,
    ) or sc.joints:  # fmt: skip
        return (
            "the two-stage engine flies one weld, one spring, one thruster, one parachute "
            "and one pair, and no joint"
        )
    booster, payload, chute = sc.body(BOOSTER), sc.body(PAYLOAD), three[0]
    reason = _airframe_reason(sc, booster, payload)
    if reason:
        return reason
    weld, spring, thr, para, pair = (
        sc.welds[0], sc.springs[0], sc.thrusters[0], sc.parachutes[0], sc.pairs[0],
    )  # fmt: skip
    if {weld.body_a, weld.body_b} != {BOOSTER, PAYLOAD}:
        return f"weld '{weld.name}' is not between booster and payload"
    if weld.release_time_s != 0.0:
        return (
            f"weld '{weld.name}' releases at {weld.release_time_s:g} s: the two-stage engine's "
            "times count from the release, the vehicle format's from the run's start"
        )
    seats = {_site(sc, spring.site_a)[0]: spring.site_a, _site(sc, spring.site_b)[0]: spring.site_b}
    if set(seats) != {BOOSTER, PAYLOAD}:
        return f"spring '{spring.name}' is not between booster and payload"
    checks = [
        _same_site(sc, seats[BOOSTER], "booster_spring_seat"),
        _same_site(sc, seats[PAYLOAD], "payload_spring_seat"),
        _same_site(sc, thr.site, "booster_base"),
        _same_site(sc, para.stowage_site, "payload_chute_stowage"),
        _same_site(sc, para.attach_site, "payload_riser_attach"),
    ]
    reason = next((c for c in checks if c), None)
    if reason:
        return reason
    if thr.body != BOOSTER or tuple(thr.direction) != (1.0, 0.0, 0.0):
        return f"thruster '{thr.name}' does not push the booster along its axis"
    if not thr.exponential or thr.start_time_s != 0.0 or thr.scale != 1.0:
        return (
            f"thruster '{thr.name}' is not the exponential law from t = 0 with scale 1 "
            "(the two-stage engine's residual thrust)"
        )
    if para.body != chute.name or para.carrier != PAYLOAD:
        return f"parachute '{para.name}' is not {chute.name}, carried by the payload"
    if tuple(para.mortar_direction) != (-1.0, 0.0, 0.0):
        return f"parachute '{para.name}''s mortar does not fire aft along the axis"
    if pair.safe_measure != "d_rel" or {pair.a, pair.b} != {BOOSTER, PAYLOAD}:
        return "the pair is not booster-payload with its safe distance on d_rel"
    aero_b, aero_p = _aero(booster), _aero(payload)
    for a in (aero_b, aero_p):
        if isinstance(a, str):
            return a
    names = {"chute": chute.name, "spring": spring.name, "thruster": thr.name,
             "parachute": para.name}  # fmt: skip
    mapping = _path_map(names)
    disp = []
    for d in sc.dispersions:
        p = _map_path(d.path, mapping, pair.name)
        if p is None:
            return f"dispersion of '{d.path}' has no two-stage counterpart"
        disp.append(dataclasses.replace(d, path=p))
    corr = []
    for c in sc.correlations:
        a, b = _map_path(c.a, mapping, pair.name), _map_path(c.b, mapping, pair.name)
        if a is None or b is None:
            return f"correlation of '{c.a}' and '{c.b}' has no two-stage counterpart"
        corr.append(dataclasses.replace(c, a=a, b=b))
    stow = _site(sc, para.stowage_site)[1]
    if para.in_carrier_mass:  # given with the parachute inside, as the two-stage engine takes it
        m_p, x_cg = payload.mass_kg, payload.x_cg_m
        inertia = (payload.ixx_kg_m2, payload.iyy_kg_m2, payload.izz_kg_m2)
    else:  # the structure and the stowed parachute, as one stage (exact to round-off)
        m_c = chute.mass_kg
        m_p = payload.mass_kg + m_c
        x_cg = (payload.mass_kg * payload.x_cg_m + m_c * stow) / m_p
        shift = m_c * (stow - x_cg) ** 2 + payload.mass_kg * (payload.x_cg_m - x_cg) ** 2
        inertia = (payload.ixx_kg_m2, payload.iyy_kg_m2 + shift, payload.izz_kg_m2 + shift)
    safe = pair.safe_distance_m or sc.analysis.safe_distance_m
    t_rel = weld.release_time_s
    return Scenario(
        name=sc.name,
        description=sc.description,
        booster=_stage(
            booster.mass_kg,
            booster.x_cg_m,
            (booster.ixx_kg_m2, booster.iyy_kg_m2, booster.izz_kg_m2),
        ),
        payload=_stage(m_p, x_cg, inertia),
        spring=PaperSpring(stiffness_n_m=spring.stiffness_n_m, compression_m=spring.compression_m),
        # the vehicle format has no covered-face drag factor: the whole C_A acts
        clamp=Clamp(release_time_s=t_rel, booster_ca_factor_clamped=1.0),
        separation=sc.separation,
        thrust=Thrust(
            level_n=thr.level_n,
            tail_off_start_s=thr.tail_off_start_s,
            tail_off_time_constant_s=thr.tail_off_time_constant_s,
            cutoff_time_s=thr.cutoff_time_s,
        ),
        parachute=PaperParachute(
            mass_kg=chute.mass_kg,
            mortar_speed_m_s=para.mortar_speed_m_s,
            bag_cd_s_m2=para.bag_cd_s_m2,
            reefed_cd_s_m2=para.reefed_cd_s_m2,
            full_cd_s_m2=para.full_cd_s_m2,
            cd_s_scale=para.cd_s_scale,
            # the two-stage clock counts from the release: ejection at
            # t_release + (reefed_start - launch_clock), here eject_time_s
            launch_clock_at_release_s=t_rel,
            reefed_start_launch_s=para.eject_time_s,
            full_start_launch_s=para.disreef_time_s,
            reefed_fill_time_s=para.reefed_fill_time_s,
            full_fill_time_s=para.full_fill_time_s,
            fill_exponent=para.fill_exponent,
            riser_length_m=para.riser_length_m,
            riser_stiffness_n_m=para.riser_stiffness_n_m,
            riser_damping_ratio=para.riser_damping_ratio,
        ),
        aero=AeroSet(booster=aero_b, payload=aero_p),
        environment=sc.environment,
        integration=sc.integration,
        analysis=dataclasses.replace(sc.analysis, safe_distance_m=safe),
        uncertainty=sc.uncertainty,
        dispersions=tuple(disp),
        correlations=tuple(corr),
        mjcf="scene.xml",
        reference=sc.reference,
        origin=sc.origin,
    )


def _stage(mass_kg: float, x_cg_m: float, inertia: tuple[float, float, float]) -> Stage:
    return Stage(
        mass_kg=mass_kg, x_cg_m=x_cg_m,
        ixx_kg_m2=inertia[0], iyy_kg_m2=inertia[1], izz_kg_m2=inertia[2],
    )  # fmt: skip


# The two-stage paths that a vehicle's own paths say the same of, by prefix (the
# inverse of `lower`); None: no counterpart (the clock's origin, the clamped
# C_A factor, the wake, the MJCF). `vehicle_path` fills in the names.
_BACK = (
    ("parachute.launch_clock_at_release_s", None),
    ("parachute.reefed_start_launch_s", "parachutes.{parachute}.eject_time_s"),
    ("parachute.full_start_launch_s", "parachutes.{parachute}.disreef_time_s"),
    ("parachute.mass_kg", "bodies.{chute}.mass_kg"),
    ("parachute.", "parachutes.{parachute}."),
    ("clamp.release_time_s", "welds.{weld}.release_time_s"),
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
