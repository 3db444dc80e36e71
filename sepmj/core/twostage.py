"""Which engine flies a vehicle scenario, and the two-stage engine's form of it.

sepmj has two engines (docs/explanation/vehicles.md, "Which engine flies it"):

* the general one (`sepmj.sim.nbody`) flies any vehicle;
* the two-stage one (`sepmj.sim.engine`) flies a booster, a payload and a
  parachute on the airframe of `mjcf/vehicle.xml`: the paper case. Its
  velocity reading is second order (leapfrog), the general one's first, and it
  is what every figure of the paper case was checked with.

A vehicle that the two-stage engine can fly exactly (`lower`) is flown by it,
unless its `integration.engine` says "general": a vehicle written in the vehicle
format then gives the same numbers, bit for bit, as the same vehicle in the
booster / payload format. `lower` returns the booster / payload `Scenario`, or
the reason the vehicle is outside the two-stage engine, which
`integration.engine = "two-stage"` reports as bad input.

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
  (`PATHS`);
* wakes only of the booster behind the payload and the canopy and of the
  parachute behind the payload, at their default sites, with one set of
  parameters (its [aero.wake]); a covered face only the booster's (its clamped
  C_A factor).
"""

from __future__ import annotations

import dataclasses

from sepmj.core import carried
from sepmj.core.airframe import (  # noqa: F401  (airframe: re-exported)
    BOOSTER,
    PAYLOAD,
    airframe,
    airframe_reason,
    same_site,
    site_of,
)
from sepmj.core.errors import ScenarioError
from sepmj.core.schema import (
    Aero,
    AeroSet,
    Clamp,
    Scenario,
    Stage,
    Thrust,
    Wake,
)
from sepmj.core.schema import Parachute as PaperParachute
from sepmj.core.schema import Spring as PaperSpring
from sepmj.core.twostage_paths import (  # noqa: F401  (vehicle_path: re-exported)
    PATHS,
    two_stage_path,
    vehicle_path,
    vehicle_to_two_stage,
)
from sepmj.core.validation import validate
from sepmj.core.vschema import Body, VehicleScenario

ENGINES = ("auto", "general", "two-stage")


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
    reason = airframe_reason(sc, booster, payload)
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
    if sc.analysis.times_relative_to != "run":
        return (
            f'analysis.times_relative_to = "{sc.analysis.times_relative_to}": the two-stage '
            "engine's times count from the clamp release, not from the pair's opening"
        )
    seats = {site_of(sc, s)[0]: s for s in (spring.site_a, spring.site_b)}
    if set(seats) != {BOOSTER, PAYLOAD}:
        return f"spring '{spring.name}' is not between booster and payload"
    checks = [
        same_site(sc, seats[BOOSTER], "booster_spring_seat"),
        same_site(sc, seats[PAYLOAD], "payload_spring_seat"),
        same_site(sc, thr.site, "booster_base"),
        same_site(sc, para.stowage_site, "payload_chute_stowage"),
        same_site(sc, para.attach_site, "payload_riser_attach"),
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
    if pair.d_rel_reference != "with_stowed":
        return (
            "the pair's d_rel is not measured from the payload's CG with its parachute "
            'stowed (d_rel_reference = "with_stowed"), the two-stage engine\'s'
        )
    aero_b, aero_p = _aero(booster), _aero(payload)
    for a in (aero_b, aero_p):
        if isinstance(a, str):
            return a
    wake = _wake(sc, chute.name)
    if isinstance(wake, str):
        return wake
    if weld.covered_body not in ("", BOOSTER):
        return (
            f"weld '{weld.name}' covers the {weld.covered_body}'s face: the two-stage engine's "
            "clamped C_A factor is the booster's"
        )
    names = {"chute": chute.name, "spring": spring.name, "thruster": thr.name,
             "parachute": para.name}  # fmt: skip
    mapping = vehicle_to_two_stage(names, para.in_carrier_mass)
    disp = []
    for d in sc.dispersions:
        p = two_stage_path(d.path, mapping, pair.name)
        if p is None:
            return f"dispersion of '{d.path}' has no two-stage counterpart"
        disp.append(dataclasses.replace(d, path=p))
    corr = []
    for c in sc.correlations:
        a, b = two_stage_path(c.a, mapping, pair.name), two_stage_path(c.b, mapping, pair.name)
        if a is None or b is None:
            return f"correlation of '{c.a}' and '{c.b}' has no two-stage counterpart"
        corr.append(dataclasses.replace(c, a=a, b=b))
    stow = site_of(sc, para.stowage_site)[1]
    if para.in_carrier_mass:  # given with the parachute inside, as the two-stage engine takes it
        m_p, x_cg = payload.mass_kg, payload.x_cg_m
        inertia = (payload.ixx_kg_m2, payload.iyy_kg_m2, payload.izz_kg_m2)
    else:  # the structure and the stowed parachute, as one stage (exact to round-off)
        m_p, x_cg, inertia = carried.combine(
            payload.mass_kg, payload.x_cg_m,
            (payload.ixx_kg_m2, payload.iyy_kg_m2, payload.izz_kg_m2), chute.mass_kg, stow,
        )  # fmt: skip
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
        # the weld's covered face: the booster's clamped C_A factor (1: none)
        clamp=Clamp(release_time_s=t_rel, booster_ca_factor_clamped=weld.covered_ca_factor),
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
        aero=AeroSet(booster=aero_b, payload=aero_p, wake=wake),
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


# The two-stage engine's wakes (`schema.Wake`'s switches): (leader, follower).
WAKES = {
    "booster_behind_payload": (PAYLOAD, BOOSTER),
    "booster_behind_chute": ("{chute}", BOOSTER),
    "chute_behind_payload": (PAYLOAD, "{chute}"),
}


def _wake(sc: VehicleScenario, chute: str) -> Wake | str:
    """The two-stage engine's [aero.wake] of a vehicle's wakes, or the reason it has
    none: its three wakes, at their default sites, with one set of parameters."""
    if not sc.wakes:
        return Wake()
    pairs = {k: (a.format(chute=chute), b.format(chute=chute)) for k, (a, b) in WAKES.items()}
    params = ("beta", "virtual_origin_diameters", "min_q_ratio", "mach", "spread_factor")
    first = sc.wakes[0]
    for w in sc.wakes:
        if (w.leader, w.follower) not in pairs.values() or w.leader_site or w.follower_site:
            return (
                f"wake '{w.name}': the two-stage engine flies the booster behind the payload "
                "and the canopy, and the parachute behind the payload, at their default sites"
            )
        if any(getattr(w, k) != getattr(first, k) for k in params):
            return f"wake '{w.name}': the two-stage engine's wakes share one set of parameters"
    on = {(w.leader, w.follower) for w in sc.wakes}
    return Wake(
        enabled=True,
        **{k: pair in on for k, pair in pairs.items()},
        **{k: getattr(first, k) for k in params},
    )


def _stage(mass_kg: float, x_cg_m: float, inertia: tuple[float, float, float]) -> Stage:
    return Stage(
        mass_kg=mass_kg, x_cg_m=x_cg_m,
        ixx_kg_m2=inertia[0], iyy_kg_m2=inertia[1], izz_kg_m2=inertia[2],
    )  # fmt: skip


def engine_form(vsc: VehicleScenario, fname: str) -> Scenario | VehicleScenario:
    """The scenario as its engine takes it: a vehicle the two-stage engine flies
    exactly becomes its booster / payload `Scenario` (validated), unless
    integration.engine is "general"; "two-stage" on one it cannot fly is a
    ScenarioError naming the condition."""
    engine = vsc.integration.engine
    if engine == "general":
        return vsc
    low = lower(vsc)
    if isinstance(low, str):
        if engine == "two-stage":
            raise ScenarioError(
                fname, "integration.engine", f"the two-stage engine cannot fly it: {low}"
            )
        return vsc
    validate(low, fname)
    return low
