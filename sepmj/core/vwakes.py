"""The checks of a vehicle's wakes and covered faces (`sepmj.core.vvalidate`'s part).

A wake (`vparts.WakePair`) names two different bodies, each with aerodynamics or
a parachute's canopy, sites on them (or a body whose default site is its base or
nose), a usable half-width table, and is listed once; the wakes form no cycle (a
body cannot fly in the wake of a body that flies in its own). A weld's covered
face (`vparts.Weld.covered_body`) is one of the weld's two bodies and has a C_A
table for the factor to act on.
"""

from __future__ import annotations

from sepmj.core.errors import ScenarioError
from sepmj.core.validation import validate_wake_tables
from sepmj.core.vmechanisms import _unknown


def default_wake_sites(sc, w) -> tuple[str, str]:
    """(leader_site, follower_site) of a wake, its defaults filled in: a 6-DOF
    leader's NAME_base and follower's NAME_nose; a 3-DOF body's NAME_cg."""
    dof = {b.name: b.dof for b in sc.bodies}
    lead = w.leader_site or (f"{w.leader}_base" if dof[w.leader] == 6 else f"{w.leader}_cg")
    foll = w.follower_site or (f"{w.follower}_nose" if dof[w.follower] == 6 else f"{w.follower}_cg")
    return lead, foll


def validate_wakes(sc, names: dict, sites: dict, fname: str) -> None:
    """ScenarioError for the first wake that cannot be flown (module docstring)."""
    canopies = {p.body for p in sc.parachutes}
    seen: set[tuple[str, str]] = set()
    for w in sc.wakes:
        key = f"wakes.{w.name}"
        for side in ("leader", "follower"):
            name = getattr(w, side)
            if name not in names:
                raise _unknown(fname, f"{key}.{side}", "body", name, names)
            b = sc.bodies[names[name]]
            if b.aero is None and name not in canopies:
                raise ScenarioError(
                    fname, f"{key}.{side}",
                    f"'{name}' has no aerodynamics ([bodies.aero]) and is no parachute's "
                    "canopy: it has no wake and no load for a wake to change",
                )  # fmt: skip
        if w.leader == w.follower:
            raise ScenarioError(fname, f"{key}.follower", "a body does not fly in its own wake")
        lead = sc.bodies[names[w.leader]]
        if not w.leader_site and lead.dof == 6 and lead.geometry is None:
            raise ScenarioError(
                fname, f"{key}.leader_site",
                f"'{w.leader}' has no geometry, so no base: name the site at its base's centre",
            )  # fmt: skip
        for side, site in zip(("leader", "follower"), default_wake_sites(sc, w), strict=True):
            if site not in sites:
                raise _unknown(fname, f"{key}.{side}_site", "site", site, sites)
            if sites[site] != getattr(w, side):
                raise ScenarioError(
                    fname, f"{key}.{side}_site",
                    f"site '{site}' is on '{sites[site]}', not on '{getattr(w, side)}'",
                )  # fmt: skip
        if (w.leader, w.follower) in seen:
            raise ScenarioError(
                fname, key, f"the wake of {w.leader} on {w.follower} is listed twice"
            )
        seen.add((w.leader, w.follower))
        validate_wake_tables(w, key, fname)
    order = wake_order([b.name for b in sc.bodies], [(w.leader, w.follower) for w in sc.wakes])
    if order is None:
        raise ScenarioError(
            fname, "wakes",
            "the wakes form a cycle: a body flies in the wake of a body that flies in its own",
        )  # fmt: skip


def wake_order(bodies: list[str], edges: list[tuple[str, str]]) -> list[int] | None:
    """The bodies' indices with every leader before its followers (the force pass's
    order; the listed order where no wake decides), or None for a cycle."""
    left = list(range(len(bodies)))
    out: list[int] = []
    while left:
        done = {bodies[i] for i in out}
        ready = [
            i for i in left
            if all(a in done for a, f in edges if f == bodies[i] and a != bodies[i])
        ]  # fmt: skip
        if not ready:
            return None
        out.append(ready[0])
        left.remove(ready[0])
    return out


def validate_covered(sc, names: dict, fname: str) -> None:
    """ScenarioError for a weld whose covered face is not one of its bodies, or has
    no C_A table, or a covered_ca_factor without a covered_body."""
    for w in sc.welds:
        key = f"welds.{w.name}"
        if not w.covered_body:
            if w.covered_ca_factor != 1.0:
                raise ScenarioError(
                    fname, f"{key}.covered_ca_factor",
                    "name the body whose face the weld covers (covered_body)",
                )  # fmt: skip
            continue
        if w.covered_body not in (w.body_a, w.body_b):
            raise ScenarioError(
                fname, f"{key}.covered_body",
                f"'{w.covered_body}' is not one of the weld's bodies ({w.body_a}, {w.body_b})",
            )  # fmt: skip
        a = sc.bodies[names[w.covered_body]].aero
        if a is None or not a.mach:
            raise ScenarioError(
                fname, f"{key}.covered_body",
                f"'{w.covered_body}' has no C_A table for covered_ca_factor to act on",
            )  # fmt: skip
