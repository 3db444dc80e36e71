"""Propellant that a thruster burns (`sepmj.core.vparts.Thruster`): how much it
uses, and the mass, CG and inertia of its body as it goes.

A body's mass_kg, x_cg_m and inertia are its wet ones, propellant loaded.
`dry` takes every tank out (parallel-axis theorem about the axis: the body's
CG and the tanks lie on it, so the inertia stays diagonal); `wet` puts what
is left back in. A tank keeps its CG station and its shape while it drains,
its own inertia in proportion to its mass. The functions take floats or (N,)
arrays alike. `validate_propellant` is the scenario's check.
"""

from __future__ import annotations

import math

import numpy as np

from sepmj.core.errors import ScenarioError
from sepmj.core.vsites import site_of

# Standard gravity, m/s^2: the g0 of a specific impulse (exact, by definition).
G0_M_S2 = 9.80665
# A burn may use this fraction more than the propellant loaded before it is
# refused: round-off of the two integrals (a burn that uses it all is allowed).
BURN_ROUNDOFF = 1e-9


def table_integral(tau_s, time_s, values):
    """The integral of a table's linear interpolation from its first time to
    tau_s (zero before it, the total after its last time). tau_s: float or (N,)."""
    ts, fs = np.asarray(time_s, float), np.asarray(values, float)
    knots = np.concatenate([[0.0], np.cumsum(0.5 * np.diff(ts) * (fs[1:] + fs[:-1]))])
    x = np.clip(tau_s, ts[0], ts[-1])
    i = np.clip(np.searchsorted(ts, x, side="right") - 1, 0, len(ts) - 2)
    return knots[i] + 0.5 * (x - ts[i]) * (fs[i] + np.interp(x, ts, fs))


def mass_flow_table(t) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Thruster t's mass flow as a table in tau (s after its start, kg/s): one
    value is constant while its law burns (the thrust table's first time to its
    last; the exponential law's 0 to cutoff_time_s)."""
    mf = t.mass_flow_kg_s
    if len(mf) != 1:
        return t.time_s, mf
    span = (0.0, t.cutoff_time_s) if t.exponential else (t.time_s[0], t.time_s[-1])
    return span, (mf[0], mf[0])


def total_impulse_n_s(t) -> float:
    """The whole impulse of thruster t's law, scale 1, N s."""
    if not t.exponential:
        return float(table_integral(t.time_s[-1], t.time_s, t.thrust_n))
    flat = min(t.cutoff_time_s, t.tail_off_start_s)
    tail = max(t.cutoff_time_s - t.tail_off_start_s, 0.0)
    tc = t.tail_off_time_constant_s
    return t.level_n * (flat - tc * math.expm1(-tail / tc))


def total_burn_kg(t, scale=None, isp_s=None):
    """The propellant thruster t's whole burn uses, kg (scale and isp_s: float or
    (N,); default the thruster's)."""
    scale = t.scale if scale is None else scale
    if t.isp_s > 0:
        isp = t.isp_s if isp_s is None else isp_s
        return total_impulse_n_s(t) * scale / (isp * G0_M_S2)
    ts, vs = mass_flow_table(t)
    return float(table_integral(ts[-1], ts, vs)) * scale


def tank_inertia(t) -> tuple[float, float, float]:
    """The propellant's (Ixx, Iyy, Izz) about its own CG at full load, kg m^2:
    as given, a solid cylinder along the axis, or zero (a point mass)."""
    if t.propellant_inertia_kg_m2:
        return tuple(t.propellant_inertia_kg_m2)
    m, r, ln = t.propellant_kg, t.propellant_diameter_m / 2, t.propellant_length_m
    return (0.5 * m * r * r, m * (3 * r * r + ln * ln) / 12, m * (3 * r * r + ln * ln) / 12)


def dry(mass_kg, x_cg_m, inertia, tanks):
    """The body without its propellant.

    Args:
        mass_kg, x_cg_m, inertia: the wet mass kg, CG station m and (Ixx, Iyy, Izz)
            about the wet CG, kg m^2.
        tanks: (propellant kg, station m, (Ixx, Iyy, Izz) about its CG kg m^2) each.

    Returns:
        (mass kg, CG station m, (Ixx, Iyy, Izz) about the dry CG kg m^2); the
        inertia may come out <= 0 for an impossible input: callers check.
    """
    m = mass_kg - sum(p for p, _, _ in tanks)
    x = (mass_kg * x_cg_m - sum(p * s for p, s, _ in tanks)) / m
    ixx = inertia[0] - sum(i[0] for _, _, i in tanks)
    tr = sum(i[1] + p * (s - x_cg_m) ** 2 for p, s, i in tanks) + m * (x - x_cg_m) ** 2
    tz = sum(i[2] + p * (s - x_cg_m) ** 2 for p, s, i in tanks) + m * (x - x_cg_m) ** 2
    return m, x, (ixx, inertia[1] - tr, inertia[2] - tz)


def wet(dry_kg, dry_x_m, dry_inertia, tanks):
    """The body with what is left in its tanks: the inverse of `dry`.

    Args:
        dry_kg, dry_x_m, dry_inertia: as `dry` returns them.
        tanks: (left kg, loaded kg, station m, (Ixx, Iyy, Izz) at full load) each;
            a tank's own inertia is in proportion to what is left.

    Returns:
        (mass kg, CG station m, (Ixx, Iyy, Izz) about that CG kg m^2).
    """
    m = dry_kg + sum(r for r, _, _, _ in tanks)
    x = (dry_kg * dry_x_m + sum(r * s for r, _, s, _ in tanks)) / m
    f = [(r, r / p, s, i) for r, p, s, i in tanks]
    ixx = dry_inertia[0] + sum(k * i[0] for _, k, _, i in f)
    iyy = dry_inertia[1] + dry_kg * (dry_x_m - x) ** 2
    izz = dry_inertia[2] + dry_kg * (dry_x_m - x) ** 2
    iyy = iyy + sum(k * i[1] + r * (s - x) ** 2 for r, k, s, i in f)
    izz = izz + sum(k * i[2] + r * (s - x) ** 2 for r, k, s, i in f)
    return m, x, (ixx, iyy, izz)


def tanks_of(sc, body: str) -> list:
    """The burning thrusters of a body."""
    return [t for t in sc.thrusters if t.body == body and t.propellant_kg > 0]


def validate_propellant(sc, fname: str) -> None:
    """ScenarioError for a thruster's propellant keys that do not fit together,
    or a burn its body cannot hold."""
    for t in sc.thrusters:
        key = f"thrusters.{t.name}"
        _check_keys(sc, t, key, fname)
    carriers = {p.carrier for p in sc.parachutes} | {p.body for p in sc.parachutes}
    for b in sc.bodies:
        tanks = tanks_of(sc, b.name)
        if not tanks:
            continue
        key = f"thrusters.{tanks[0].name}.propellant_kg"
        if b.name in carriers:
            raise ScenarioError(
                fname, key,
                f"'{b.name}' carries or is a parachute: a burning body's mass is not yet "
                "followed by the mortar's recoil",
            )  # fmt: skip
        if b.dof != 6 or b.y_cg_m or b.z_cg_m:
            raise ScenarioError(
                fname, key,
                f"propellant burns on a 6-DOF body with its CG on its axis (y = z = 0): "
                f"'{b.name}' has dof = {b.dof}, CG ({b.y_cg_m}, {b.z_cg_m})",
            )  # fmt: skip
        load = sum(t.propellant_kg for t in tanks)
        if not load < b.mass_kg:
            raise ScenarioError(
                fname, key,
                f"'{b.name}' ({b.mass_kg} kg, propellant included) cannot hold {load} kg "
                "of propellant: its dry mass would be <= 0",
            )  # fmt: skip
        parts = [
            (t.propellant_kg, site_of(sc, t.propellant_site)[1], tank_inertia(t)) for t in tanks
        ]
        _, _, inertia = dry(b.mass_kg, b.x_cg_m, (b.ixx_kg_m2, b.iyy_kg_m2, b.izz_kg_m2), parts)
        if min(inertia) <= 0:
            raise ScenarioError(
                fname, key,
                f"'{b.name}' (Ixx, Iyy, Izz {b.ixx_kg_m2}, {b.iyy_kg_m2}, {b.izz_kg_m2} kg m^2, "
                "propellant included) would have a dry inertia <= 0 "
                f"({', '.join(f'{v:.6g}' for v in inertia)}) once its propellant is out",
            )  # fmt: skip


def _check_keys(sc, t, key: str, fname: str) -> None:
    given = [k for k in ("isp_s", "propellant_diameter_m", "propellant_length_m") if getattr(t, k)]
    given += [k for k in ("mass_flow_kg_s", "propellant_inertia_kg_m2") if getattr(t, k)]
    given += ["propellant_site"] if t.propellant_site else []
    if not t.propellant_kg > 0:
        if given:
            raise ScenarioError(
                fname, f"{key}.{given[0]}", "needs propellant to burn: give propellant_kg > 0"
            )
        return
    if (t.isp_s > 0) == bool(t.mass_flow_kg_s):
        raise ScenarioError(
            fname, f"{key}.isp_s",
            "a burning thruster needs one of isp_s (s) or mass_flow_kg_s (kg/s), not both",
        )  # fmt: skip
    mf = t.mass_flow_kg_s
    if mf:
        n = len(t.time_s)
        if len(mf) != 1 and (t.exponential or len(mf) != n):
            what = "one value" if t.exponential else f"one value or {n}, one per time_s"
            raise ScenarioError(fname, f"{key}.mass_flow_kg_s", f"needs {what}")
        if any(not (v >= 0 and math.isfinite(v)) for v in mf):
            raise ScenarioError(fname, f"{key}.mass_flow_kg_s", "mass flow must be >= 0")
        if t.exponential and not t.cutoff_time_s < 1e8:
            raise ScenarioError(
                fname, f"{key}.cutoff_time_s",
                "a constant mass flow on the exponential law burns until cutoff_time_s: give one",
            )  # fmt: skip
    if not t.propellant_site:
        raise ScenarioError(
            fname, f"{key}.propellant_site", "where the propellant sits: a site of the body"
        )
    where = site_of(sc, t.propellant_site)
    if where is None:
        raise ScenarioError(fname, f"{key}.propellant_site", f"unknown site '{t.propellant_site}'")
    body, _, y, z = where
    if body != t.body:
        raise ScenarioError(
            fname, f"{key}.propellant_site",
            f"site '{t.propellant_site}' must be a site of '{t.body}'",
        )  # fmt: skip
    if y or z:
        raise ScenarioError(
            fname, f"{key}.propellant_site",
            f"site '{t.propellant_site}' must lie on the body's axis (y = z = 0): "
            "the inertia stays diagonal in the body frame",
        )  # fmt: skip
    pi = t.propellant_inertia_kg_m2
    if pi and (t.propellant_diameter_m or t.propellant_length_m):
        raise ScenarioError(
            fname, f"{key}.propellant_inertia_kg_m2",
            "give the propellant's inertia or its cylinder (diameter, length), not both",
        )  # fmt: skip
    if pi and (len(pi) != 3 or min(pi) < 0):
        raise ScenarioError(
            fname, f"{key}.propellant_inertia_kg_m2", "needs three numbers >= 0 (Ixx, Iyy, Izz)"
        )
    burn = total_burn_kg(t)
    if burn > t.propellant_kg * (1 + BURN_ROUNDOFF):
        raise ScenarioError(
            fname, f"{key}.propellant_kg",
            f"the burn uses {burn:.6g} kg of propellant, more than the {t.propellant_kg} kg "
            "loaded: raise it, or shorten the burn",
        )  # fmt: skip
