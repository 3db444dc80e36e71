"""A carrier's mass properties with a stowed parachute inside, and without it.

A stage's mass properties are often given with its parachute stowed inside
(the paper's Table 2 gives the payload's so). `split` takes the parachute out:
the structure's mass, the shift of its CG along the axis, and its inertia about
its own CG by the parallel-axis theorem. The parachute is a point mass on the
axis, so only the transverse moments change. It is the one formula: the paper
engine (`sepmj.sim.model.split_payload`) and the vehicle engine
(`structures`, for a parachute with `in_carrier_mass`) both call it;
`combine` is its inverse (`sepmj.core.twostage`, for a payload given without).
"""

from __future__ import annotations

import dataclasses

from sepmj.core.vschema import VehicleScenario
from sepmj.core.vsites import site_of


def split(
    mass_kg: float, inertia: tuple[float, float, float], chute_kg: float, stowage_x_m: float
) -> tuple[float, float, tuple[float, float, float]]:
    """The structure's mass properties, given the stage's and the stowed chute's.

    Args:
        mass_kg: stage mass with the parachute, kg.
        inertia: (Ixx, Iyy, Izz) of the stage about its CG, kg m^2.
        chute_kg: parachute and bag mass, kg.
        stowage_x_m: stowage point on the axis, body x from the stage CG (forward
            positive), m.

    Returns:
        (mass kg, CG body x from the stage CG m, (Ixx, Iyy, Izz) about it kg m^2).
        The inertia may come out <= 0 for an impossible input: callers check.
    """
    ms = mass_kg - chute_kg
    xs = -chute_kg * stowage_x_m / ms
    # about the stage CG: I = I_s + ms xs^2 + mc xc^2 (transverse axes only)
    transverse = chute_kg * stowage_x_m**2 + ms * xs**2
    ixx, iyy, izz = inertia
    return ms, xs, (ixx, iyy - transverse, izz - transverse)


def combine(
    mass_kg: float,
    x_cg_m: float,
    inertia: tuple[float, float, float],
    chute_kg: float,
    stowage_station_m: float,
) -> tuple[float, float, tuple[float, float, float]]:
    """The stage's mass properties, given the structure's and the stowed chute's:
    the inverse of `split` (exact to round-off).

    Args:
        mass_kg, x_cg_m, inertia: the structure's mass kg, CG station m (aft of
            the forward end) and (Ixx, Iyy, Izz) about its CG, kg m^2.
        chute_kg: parachute and bag mass, kg.
        stowage_station_m: the stowage point's station on the axis, m.

    Returns:
        (mass kg, CG station m, (Ixx, Iyy, Izz) about the stage CG kg m^2).
    """
    m = mass_kg + chute_kg
    x = (mass_kg * x_cg_m + chute_kg * stowage_station_m) / m
    shift = chute_kg * (stowage_station_m - x) ** 2 + mass_kg * (x_cg_m - x) ** 2
    return m, x, (inertia[0], inertia[1] + shift, inertia[2] + shift)


def structures(sc: VehicleScenario) -> VehicleScenario:
    """sc with every carrier of an `in_carrier_mass` parachute as its structure
    alone: its mass, CG station and inertia less the stowed parachute's, which
    the vehicle engine carries as a body of its own. sc itself if none is."""
    bodies = {b.name: b for b in sc.bodies}
    for p in sc.parachutes:
        if not p.in_carrier_mass:
            continue
        c = bodies[p.carrier]
        stow_station = site_of(sc, p.stowage_site)[1]
        ms, xs, inertia = split(
            c.mass_kg,
            (c.ixx_kg_m2, c.iyy_kg_m2, c.izz_kg_m2),
            bodies[p.body].mass_kg,
            c.x_cg_m - stow_station,  # stations run aft, body x forward
        )
        bodies[p.carrier] = dataclasses.replace(
            c,
            mass_kg=ms,
            x_cg_m=c.x_cg_m - xs,
            ixx_kg_m2=inertia[0],
            iyy_kg_m2=inertia[1],
            izz_kg_m2=inertia[2],
        )
    if all(bodies[b.name] is b for b in sc.bodies):
        return sc
    return dataclasses.replace(sc, bodies=tuple(bodies[b.name] for b in sc.bodies))
