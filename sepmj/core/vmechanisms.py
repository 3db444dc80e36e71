"""The checks of a vehicle's mechanisms and pairs (`sepmj.core.vvalidate`'s part):
each weld, joint, spring, thruster and parachute names bodies and sites that
exist, on the right bodies, with a usable axis, direction or table; each pair
two different bodies with collision geometry, listed once."""

from __future__ import annotations

import math

from sepmj.core.errors import ScenarioError
from sepmj.core.validation import _increasing
from sepmj.core.vschema import JOINT_KINDS

_PLURAL = {"body": "bodies", "site": "sites"}


def _unknown(fname: str, key: str, what: str, name: str, known) -> ScenarioError:
    import difflib

    close = difflib.get_close_matches(name, list(known), n=1)
    hint = f"; did you mean '{close[0]}'?" if close else ""
    return ScenarioError(
        fname,
        key,
        f"unknown {what} '{name}'{hint} (the vehicle's {_PLURAL[what]}: {', '.join(known)})",
    )


# A joint's keys of its torque about a hinge axis (a ball has none).
HINGE_TORQUE_KEYS = (
    "torque_n_m", "stiffness_n_m_rad", "free_angle_deg", "damping_n_m_s_rad",
    "torque_angle_deg", "torque_angle_n_m",
)  # fmt: skip


def _check_torque_table(j, key: str, fname: str) -> None:
    """A hinge's free angle only with its spring; its torque-angle table: >= 2
    increasing angles within +-180 deg (the hinge angle's range), one finite
    torque each."""
    if j.free_angle_deg and not j.stiffness_n_m_rad:
        raise ScenarioError(
            fname, f"{key}.free_angle_deg", "is the spring's: give stiffness_n_m_rad > 0"
        )
    a, tq = j.torque_angle_deg, j.torque_angle_n_m
    if not a and not tq:
        return
    if len(a) < 2 or not _increasing(a) or a[0] < -180 or a[-1] > 180:
        raise ScenarioError(
            fname, f"{key}.torque_angle_deg",
            "needs >= 2 strictly increasing angles in [-180, 180] deg (the hinge angle's range)",
        )  # fmt: skip
    if len(tq) != len(a) or any(not math.isfinite(v) for v in tq):
        raise ScenarioError(
            fname, f"{key}.torque_angle_n_m", f"needs {len(a)} finite values, one per angle"
        )


def _validate_mechanisms(sc, names, sites, fname) -> None:
    mech: set[str] = set()

    def named(sec: str, i: int, name: str) -> str:
        key = f"{sec}.{name}"
        if name in mech:
            raise ScenarioError(fname, f"{key}.name", f"there is already a mechanism '{name}'")
        mech.add(name)
        return key

    for i, w in enumerate(sc.welds):
        key = named("welds", i, w.name)
        for side in ("body_a", "body_b"):
            if getattr(w, side) not in names:
                raise _unknown(fname, f"{key}.{side}", "body", getattr(w, side), names)
        if w.body_a == w.body_b:
            raise ScenarioError(fname, f"{key}.body_b", "a weld holds two different bodies")
    for i, j in enumerate(sc.joints):
        key = named("joints", i, j.name)
        for side in ("body", "parent"):
            if getattr(j, side) not in names:
                raise _unknown(fname, f"{key}.{side}", "body", getattr(j, side), names)
        if j.body == j.parent:
            raise ScenarioError(fname, f"{key}.parent", "a joint pins a body to another body")
        if j.kind not in JOINT_KINDS:
            raise ScenarioError(fname, f"{key}.kind", f"must be one of {', '.join(JOINT_KINDS)}")
        if sc.bodies[names[j.body]].dof != 6:
            raise ScenarioError(fname, f"{key}.body", "a joint turns a 6-DOF body")
        if j.site not in sites:
            raise _unknown(fname, f"{key}.site", "site", j.site, sites)
        if sites[j.site] != j.body:
            raise ScenarioError(
                fname, f"{key}.site", f"site '{j.site}' is on '{sites[j.site]}', not on '{j.body}'"
            )
        if j.kind == "hinge":
            if len(j.axis) != 3 or math.hypot(*j.axis) < 1e-9:
                raise ScenarioError(
                    fname, f"{key}.axis", "a hinge needs an axis: three numbers, not all zero"
                )
            _check_torque_table(j, key, fname)
        elif j.release_angle_deg:
            raise ScenarioError(
                fname, f"{key}.release_angle_deg", "only a hinge releases at an angle"
            )
        else:
            for k in HINGE_TORQUE_KEYS:
                if getattr(j, k):
                    raise ScenarioError(
                        fname, f"{key}.{k}", "only a hinge has a torque about its axis"
                    )
        if j.release_time_s <= j.engage_time_s:
            raise ScenarioError(fname, f"{key}.release_time_s", "must come after engage_time_s")
    for i, s in enumerate(sc.springs):
        key = named("springs", i, s.name)
        for side in ("site_a", "site_b"):
            if getattr(s, side) not in sites:
                raise _unknown(fname, f"{key}.{side}", "site", getattr(s, side), sites)
        if sites[s.site_a] == sites[s.site_b]:
            raise ScenarioError(fname, f"{key}.site_b", "a spring acts between two bodies")
    for i, t in enumerate(sc.thrusters):
        key = named("thrusters", i, t.name)
        if t.body not in names:
            raise _unknown(fname, f"{key}.body", "body", t.body, names)
        if t.site not in sites:
            raise _unknown(fname, f"{key}.site", "site", t.site, sites)
        if sites[t.site] != t.body:
            raise ScenarioError(
                fname, f"{key}.site", f"site '{t.site}' is on '{sites[t.site]}', not on '{t.body}'"
            )
        if len(t.direction) != 3 or math.hypot(*t.direction) < 1e-9:
            raise ScenarioError(fname, f"{key}.direction", "needs three numbers, not all zero")
        if t.exponential:
            if t.time_s or t.thrust_n:
                raise ScenarioError(
                    fname,
                    f"{key}.level_n",
                    "a thruster has one law: a table (time_s, thrust_n) or the exponential "
                    "tail-off (level_n > 0), not both",
                )
            continue
        if len(t.time_s) < 2 or not _increasing(t.time_s):
            raise ScenarioError(
                fname,
                f"{key}.time_s",
                "needs >= 2 strictly increasing times (s after start_time_s), "
                "or the exponential law's level_n > 0 instead of a table",
            )
        if len(t.thrust_n) != len(t.time_s):
            raise ScenarioError(
                fname, f"{key}.thrust_n", f"needs {len(t.time_s)} values, one per time"
            )
        if any(not (v >= 0 and math.isfinite(v)) for v in t.thrust_n):
            raise ScenarioError(
                fname,
                f"{key}.thrust_n",
                "thrust must be >= 0: a retro-rocket points its direction aft",
            )


def _validate_parachutes(sc, names, sites, fname) -> None:
    canopies: set[str] = set()
    mech = {m.name for sec in (sc.welds, sc.joints, sc.springs, sc.thrusters) for m in sec}
    for p in sc.parachutes:
        key = f"parachutes.{p.name}"
        if sc.environment.earth != "flat":
            raise ScenarioError(
                fname,
                key,
                "parachutes fly on the flat Earth model only for now (environment.earth)",
            )
        if p.name in mech:
            raise ScenarioError(fname, f"{key}.name", f"there is already a mechanism '{p.name}'")
        mech.add(p.name)
        for side in ("body", "carrier"):
            if getattr(p, side) not in names:
                raise _unknown(fname, f"{key}.{side}", "body", getattr(p, side), names)
        b = sc.bodies[names[p.body]]
        if b.dof != 3:
            raise ScenarioError(
                fname, f"{key}.body", f"'{p.body}' must be a 3-DOF body (dof = 3): a canopy"
            )
        if p.body == p.carrier or p.body in canopies:
            raise ScenarioError(
                fname, f"{key}.body", f"'{p.body}' is already a canopy or the carrier"
            )
        canopies.add(p.body)
        if b.geometry is not None and b.geometry.collision:
            raise ScenarioError(
                fname, f"{key}.body",
                f"'{p.body}' rides stowed inside '{p.carrier}': "
                "give its geometry collision = false",
            )  # fmt: skip
        for side in ("stowage_site", "attach_site"):
            s = getattr(p, side)
            if s not in sites:
                raise _unknown(fname, f"{key}.{side}", "site", s, sites)
            if sites[s] != p.carrier:
                raise ScenarioError(
                    fname, f"{key}.{side}", f"site '{s}' is on '{sites[s]}', not on '{p.carrier}'"
                )
        if len(p.mortar_direction) != 3 or math.hypot(*p.mortar_direction) < 1e-9:
            raise ScenarioError(
                fname, f"{key}.mortar_direction", "needs three numbers, not all zero"
            )
        if p.in_carrier_mass:
            _check_in_carrier_mass(sc, p, names, fname)
        if not p.disreef_time_s > p.eject_time_s:
            raise ScenarioError(fname, f"{key}.disreef_time_s", "must come after eject_time_s")
        if p.full_cd_s_m2 < p.reefed_cd_s_m2:
            raise ScenarioError(fname, f"{key}.full_cd_s_m2", "must be >= reefed_cd_s_m2")


def _check_in_carrier_mass(sc, p, names, fname) -> None:
    """A carrier whose mass properties include its stowed parachute
    (`sepmj.core.carried`): on its axis, heavier than it, and with a positive
    inertia left once it is taken out."""
    from sepmj.core.carried import split
    from sepmj.core.vsites import site_of

    key = f"parachutes.{p.name}.in_carrier_mass"
    c = sc.bodies[names[p.carrier]]
    _, stow_x, stow_y, stow_z = site_of(sc, p.stowage_site)
    if c.dof != 6 or c.y_cg_m or c.z_cg_m or stow_y or stow_z:
        raise ScenarioError(
            fname, key,
            f"needs '{p.carrier}' 6-DOF with its CG and the stowage site "
            f"'{p.stowage_site}' on its axis (y = z = 0)",
        )  # fmt: skip
    m_c = sc.bodies[names[p.body]].mass_kg
    ms, _, inertia = split(
        c.mass_kg, (c.ixx_kg_m2, c.iyy_kg_m2, c.izz_kg_m2), m_c, c.x_cg_m - stow_x
    )
    if not ms > 0 or min(inertia) <= 0:
        raise ScenarioError(
            fname, key,
            f"'{p.carrier}' ({c.mass_kg} kg, Iyy {c.iyy_kg_m2} kg m^2) cannot hold "
            f"'{p.body}' ({m_c} kg at station {stow_x} m): its structure would have "
            "no mass or a negative inertia left",
        )  # fmt: skip


# A pair's d_rel reference points (`vschema.Pair.d_rel_reference`).
D_REL_REFERENCES = ("structure", "with_stowed")


def _validate_pairs(sc, names, fname) -> None:
    seen: set[frozenset] = set()
    for p in sc.pairs:
        key = f"pairs.{p.name}"
        for side in ("a", "b"):
            if getattr(p, side) not in names:
                raise _unknown(fname, f"{key}.{side}", "body", getattr(p, side), names)
        if p.a == p.b:
            raise ScenarioError(
                fname, f"{key}.b", f"a pair names two bodies; '{p.a}' is named twice"
            )
        if p.safe_measure not in ("d_rel", "clearance"):
            raise ScenarioError(fname, f"{key}.safe_measure", 'must be "d_rel" or "clearance"')
        if p.d_rel_reference not in D_REL_REFERENCES:
            raise ScenarioError(
                fname, f"{key}.d_rel_reference", 'must be "structure" or "with_stowed"'
            )
        carriers = {c.carrier for c in sc.parachutes}
        if p.d_rel_reference == "with_stowed" and not carriers & {p.a, p.b}:
            raise ScenarioError(
                fname,
                f"{key}.d_rel_reference",
                f'"with_stowed" measures a carrier from its CG with its stowed parachutes, '
                f"and neither '{p.a}' nor '{p.b}' carries a parachute",
            )
        ident = frozenset((p.a, p.b))
        if ident in seen:
            raise ScenarioError(fname, key, f"the pair {p.a}, {p.b} is listed twice")
        seen.add(ident)
        for side in ("a", "b"):
            b = sc.bodies[names[getattr(p, side)]]
            if b.geometry is None or not b.geometry.collision:
                raise ScenarioError(
                    fname,
                    f"{key}.{side}",
                    f"body '{b.name}' has no collision geometry (no [bodies.geometry]): "
                    "its clearance cannot be measured",
                )
