"""A vehicle's sites by name: the listed [[sites]] and each body's default ones.

Its own module so that the validation, the mass split (`sepmj.core.carried`)
and the two-stage airframe check (`sepmj.core.airframe`) all read sites one way
without importing each other.
"""

from __future__ import annotations

from sepmj.core.vschema import Body, VehicleScenario


def default_sites(b: Body) -> dict[str, tuple[float, float, float]]:
    """The sites every body has: NAME_nose (its forward end), NAME_base (its aft
    end) and NAME_cg, as (station, y, z), m."""
    length = b.geometry.length_m if b.geometry is not None else 0.0
    return {
        f"{b.name}_nose": (0.0, 0.0, 0.0),
        f"{b.name}_base": (length, 0.0, 0.0),
        f"{b.name}_cg": (b.x_cg_m, b.y_cg_m, b.z_cg_m),
    }


def site_of(sc: VehicleScenario, name: str) -> tuple[str, float, float, float] | None:
    """A site's (body, station, y, z), m, whether listed in [[sites]] or one of
    a body's `default_sites`; None for a name that is neither."""
    for s in sc.sites:
        if s.name == name:
            return s.body, s.x_m, s.y_m, s.z_m
    for b in sc.bodies:
        d = default_sites(b)
        if name in d:
            return (b.name, *d[name])
    return None
