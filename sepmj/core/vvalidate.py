"""The checks of a vehicle scenario (`sepmj.core.vschema`) beyond its types.

Every failure raises `ScenarioError` naming the file, the key and the reason:
two bodies of one name, a mechanism naming an unknown body or site, a pair
naming one body twice or a body without collision geometry, a hinge without
an axis, a thrust table whose times do not increase, a wake or a covered face
that cannot act (`sepmj.core.vwakes`), a CG or a site off its
body, inertias no rigid body has, dispersions that cannot be sampled; an
unknown Earth model, or a start that does not fit it (`[separation]` on the
flat Earth, `[geodetic]` on the WGS-84 one, within -90..90 deg of latitude and
-1 .. 86 km of height where there is air).
"""

from __future__ import annotations

import math

from sepmj.core import vpaths
from sepmj.core.errors import ScenarioError
from sepmj.core.schema import INTEGRATORS
from sepmj.core.validation import (
    _increasing,
    _validate_aero,
    _validate_dispersions,
    validate_earth,
)
from sepmj.core.vmechanisms import (
    _unknown,
    _validate_mechanisms,
    _validate_pairs,
    _validate_parachutes,
)
from sepmj.core.vpropellant import validate_propellant
from sepmj.core.vschema import NOSES, RATES_WRT, SHAPES, Body, VehicleScenario
from sepmj.core.vsites import default_sites, site_of  # noqa: F401  (re-exported)
from sepmj.core.vwakes import validate_covered, validate_wakes

# A site or CG may sit this far outside its body's outline (a spring seat on a
# face, a CG on a thin shell's midline): about a wall's thickness, m.
OUTLINE_SLACK_M = 0.05
# Geodetic start heights the WGS-84 Earth accepts, m: from 1 km below the
# ellipsoid (the Dead Sea shore is at -430 m) to the top of the US76 table
# (`sepmj.physics.atmosphere.ALT_MAX_M`, which the core layer does not import)
# where there is air; without air, any height from -1 km.
GEODETIC_ALT_MIN_M = -1000.0
GEODETIC_ALT_MAX_AIR_M = 86000.0


def on_body(b: Body, station_m: float, y_m: float, z_m: float) -> bool:
    """Whether a point (station aft of the forward end, y, z) lies within the
    body's outline, OUTLINE_SLACK_M included. A body without geometry has no
    outline: any point is on it."""
    s = OUTLINE_SLACK_M
    g = b.geometry
    if g is None:  # no outline to check against (a point mass, a body drawn elsewhere)
        return True
    if g.shape == "sphere":
        return (
            math.dist((station_m, y_m, z_m), (g.diameter_m / 2, 0.0, 0.0)) <= g.diameter_m / 2 + s
        )
    radius = g.diameter_m / 2 + (g.fin_span_m if g.fins else 0.0)
    return -s <= station_m <= g.length_m + s and math.hypot(y_m, z_m) <= radius + s


def validate_vehicle(sc: VehicleScenario, fname: str) -> None:
    """Cross-field and cross-reference checks of a vehicle scenario."""
    if not sc.bodies:
        raise ScenarioError(fname, "bodies", "a vehicle needs at least one body")
    names: dict[str, int] = {}
    for i, b in enumerate(sc.bodies):
        if b.name in names:
            raise ScenarioError(
                fname,
                f"bodies.{b.name}.name",
                f"two bodies are named '{b.name}' (bodies {names[b.name] + 1} and {i + 1})",
            )
        if not b.name or not b.name.replace("_", "").isalnum():
            raise ScenarioError(
                fname, f"bodies[{i}].name", f"{b.name!r}: use letters, digits and _ only"
            )
        names[b.name] = i
        _validate_body(b, f"bodies.{b.name}", fname)
    sites = _sites(sc, names, fname)
    _validate_mechanisms(sc, names, sites, fname)
    validate_propellant(sc, fname)
    _validate_parachutes(sc, names, sites, fname)
    _validate_pairs(sc, names, fname)
    validate_wakes(sc, names, sites, fname)
    validate_covered(sc, names, fname)
    _validate_common(sc, fname)
    _validate_dispersions(sc, fname, known=set(vpaths.scalar_paths(sc)))


def _validate_body(b: Body, key: str, fname: str) -> None:
    if b.dof not in (6, 3):
        raise ScenarioError(
            fname, f"{key}.dof", f"must be 6 (rigid body) or 3 (point mass), got {b.dof}"
        )
    if b.dof == 6:
        i = (b.ixx_kg_m2, b.iyy_kg_m2, b.izz_kg_m2)
        for v, ax in zip(i, ("ixx", "iyy", "izz"), strict=True):
            if not v > 0:
                raise ScenarioError(
                    fname, f"{key}.{ax}_kg_m2", f"a 6-DOF body needs it > 0, got {v!r}"
                )
        for a, c, d, ax in ((0, 1, 2, "izz"), (1, 2, 0, "ixx"), (0, 2, 1, "iyy")):
            if i[a] + i[c] < i[d]:
                raise ScenarioError(
                    fname,
                    f"{key}.{ax}_kg_m2",
                    f"principal inertias violate the triangle inequality ({i}): "
                    "no rigid body has them",
                )
    g = b.geometry
    if g is not None:
        gk = f"{key}.geometry"
        if g.shape not in SHAPES:
            raise ScenarioError(fname, f"{gk}.shape", f"must be one of {', '.join(SHAPES)}")
        if g.nose not in NOSES:
            raise ScenarioError(fname, f"{gk}.nose", f"must be one of {', '.join(NOSES)}")
        if g.nose != "flat" and not 0 < g.nose_length_m < g.length_m:
            raise ScenarioError(
                fname, f"{gk}.nose_length_m", f"a {g.nose} nose needs 0 < nose_length_m < length_m"
            )
        if g.fins < 0 or (g.fins and not (g.fin_span_m > 0 and g.fin_chord_m > 0)):
            raise ScenarioError(fname, f"{gk}.fins", "fins need fin_span_m > 0 and fin_chord_m > 0")
        if g.shape == "shell" and (g.segments < 2 or g.thickness_m >= g.diameter_m / 2):
            raise ScenarioError(
                fname,
                f"{gk}.segments",
                "a shell needs >= 2 segments and a wall thinner than its radius",
            )
        if len(g.rgba) != 4 or any(not 0 <= c <= 1 for c in g.rgba):
            raise ScenarioError(fname, f"{gk}.rgba", "needs 4 values in [0, 1]")
    if not on_body(b, b.x_cg_m, b.y_cg_m, b.z_cg_m):
        raise ScenarioError(
            fname,
            f"{key}.x_cg_m",
            f"the CG of '{b.name}' (station {b.x_cg_m} m, offset ({b.y_cg_m}, {b.z_cg_m}) m) lies "
            "outside the body's outline",
        )
    if b.aero is not None:
        a, ak = b.aero, f"{key}.aero"
        if a.mach or a.alpha_deg or a.ca:
            _validate_aero(a, ak, fname)
        if (a.ref_area_m2 == 0 or a.ref_length_m == 0) and g is None:
            raise ScenarioError(
                fname,
                f"{ak}.ref_area_m2",
                "a body without geometry needs ref_area_m2 and ref_length_m",
            )


def _sites(sc: VehicleScenario, names: dict[str, int], fname: str) -> dict[str, str]:
    """site name -> body name, every default and declared site."""
    out: dict[str, str] = {}
    for b in sc.bodies:
        out.update({s: b.name for s in default_sites(b)})
    for s in sc.sites:
        key = f"sites.{s.name}"
        if s.body not in names:
            raise _unknown(fname, f"{key}.body", "body", s.body, names)
        if s.name in out:
            raise ScenarioError(fname, f"{key}.name", f"there is already a site '{s.name}'")
        b = sc.bodies[names[s.body]]
        if not on_body(b, s.x_m, s.y_m, s.z_m):
            raise ScenarioError(
                fname,
                f"{key}.x_m",
                f"site '{s.name}' (station {s.x_m} m, offset ({s.y_m}, {s.z_m}) m) is off body "
                f"'{s.body}'",
            )
        out[s.name] = s.body
    return out


def _validate_start(sc: VehicleScenario, fname: str) -> None:
    """The Earth model and the start it needs: [separation] on the flat Earth,
    [geodetic] on the WGS-84 one."""
    e = sc.environment
    validate_earth(e.earth, fname)
    if e.earth == "flat":
        if sc.separation is None:
            raise ScenarioError(
                fname, "separation", 'required key is missing (environment.earth = "flat")'
            )
        if sc.geodetic is not None:
            raise ScenarioError(
                fname,
                "geodetic",
                'is the start on the WGS-84 Earth: set environment.earth = "wgs84"',
            )
        return
    if sc.geodetic is None:
        raise ScenarioError(
            fname, "geodetic", 'required key is missing (environment.earth = "wgs84")'
        )
    if sc.separation is not None:
        raise ScenarioError(
            fname,
            "separation",
            "is the start on the flat Earth; on the WGS-84 one the stack starts from [geodetic]",
        )
    if e.wind:
        raise ScenarioError(
            fname, "environment.wind", "the WGS-84 Earth has still air only: set it false"
        )
    if not e.earth_rotation:
        raise ScenarioError(
            fname, "environment.earth_rotation", "the WGS-84 Earth always turns: set it true"
        )
    g = sc.geodetic
    for k in ("v_ned_m_s", "euler_deg", "rates_deg_s"):
        if len(getattr(g, k)) != 3:
            raise ScenarioError(fname, f"geodetic.{k}", "needs three numbers")
    if g.rates_wrt not in RATES_WRT:
        raise ScenarioError(
            fname, "geodetic.rates_wrt", f"must be one of {', '.join(map(repr, RATES_WRT))}"
        )
    if not -90.0 <= g.lat_deg <= 90.0:  # also the field's range, for replace_path callers
        raise ScenarioError(fname, "geodetic.lat_deg", f"must lie in [-90, 90], got {g.lat_deg}")
    if g.alt_m < GEODETIC_ALT_MIN_M:
        raise ScenarioError(
            fname,
            "geodetic.alt_m",
            f"a geodetic height of {g.alt_m} m is below {GEODETIC_ALT_MIN_M:g} m",
        )
    if e.atmosphere and g.alt_m > GEODETIC_ALT_MAX_AIR_M:
        raise ScenarioError(
            fname,
            "geodetic.alt_m",
            f"a geodetic height of {g.alt_m} m is above the atmosphere table's top "
            f"({GEODETIC_ALT_MAX_AIR_M:g} m); set environment.atmosphere = false for no air",
        )


def _validate_common(sc: VehicleScenario, fname: str) -> None:
    _validate_start(sc, fname)
    if sc.environment.atmosphere_model not in ("us76", "constant"):
        raise ScenarioError(fname, "environment.atmosphere_model", 'must be "us76" or "constant"')
    if sc.integration.engine not in ("auto", "general", "two-stage"):
        raise ScenarioError(
            fname, "integration.engine", 'must be one of "auto", "general", "two-stage"'
        )
    if sc.integration.integrator not in INTEGRATORS:
        raise ScenarioError(
            fname, "integration.integrator", f"must be one of {', '.join(INTEGRATORS)}"
        )
    a = sc.analysis
    if a.times_after_release_s and (
        not _increasing(a.times_after_release_s) or a.times_after_release_s[0] <= 0
    ):
        raise ScenarioError(
            fname, "analysis.times_after_release_s", "must be positive and strictly increasing"
        )
    if a.times_after_release_s and a.times_after_release_s[-1] > a.end_after_release_s:
        raise ScenarioError(
            fname, "analysis.end_after_release_s", "must not come before the last analysis time"
        )
    _validate_clock(a, fname)
    w = sc.environment.wind_profile
    if len(w.altitude_m) < 2 or not _increasing(w.altitude_m):
        raise ScenarioError(
            fname, "environment.wind_profile.altitude_m", "needs >= 2 strictly increasing values"
        )


TIMES_RELATIVE_TO = ("run", "open")


def _validate_clock(a, fname: str) -> None:
    """analysis.times_relative_to and the clearance windows of a vehicle."""
    if a.times_relative_to not in TIMES_RELATIVE_TO:
        raise ScenarioError(
            fname, "analysis.times_relative_to",
            f'must be "run" (the run\'s clock) or "open" (after each pair\'s opening), '
            f"got {a.times_relative_to!r}",
        )  # fmt: skip
    for w in a.clearance_windows_s:
        if len(w) != 2 or not 0 <= w[0] < w[1] <= a.end_after_release_s:
            raise ScenarioError(
                fname, "analysis.clearance_windows_s",
                f"each window is [t0, t1] with 0 <= t0 < t1 <= end_after_release_s "
                f"({a.end_after_release_s:g} s), got {list(w)}",
            )  # fmt: skip
