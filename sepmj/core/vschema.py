"""The vehicle format: any number of named bodies and the mechanisms between them.

A scenario with a `[[bodies]]` array is a vehicle scenario (`VehicleScenario`);
one without is today's booster / payload / parachute format (`schema.Scenario`).
Both load through `sepmj.core.scenario.load` with the same strictness.

Frames and stations:

* The stack frame: x forward along the stack axis, y and z across it; at the
  start every body is laid out in it, then the whole stack is turned and moved
  to the separation state (`Separation`) about the system CG.
* Each body's own frame has x along its axis, nose forwards, and its origin on
  the axis at its forward end. Stations (`x_cg_m`, site `x_m`,
  `moment_ref_m`) are measured aft from that end, so a point at station s is at
  body x = -s.
* `Placement` puts a body's forward end at stack-frame (x_m, y_m, z_m), rolled
  by roll_deg about its own axis.
* On the WGS-84 Earth (`environment.earth = "wgs84"`) the stack starts from
  `[geodetic]` instead (`Geodetic`): its CG at a geodetic latitude, longitude and
  height, moving in local north-east-down, its axes at 3-2-1 Euler angles from
  local NED; the world frame is then Earth-centred inertial (ECI, equal to ECEF
  at t = 0).

Mechanisms name bodies and sites: a weld holds two bodies until its release
time; a joint (hinge or ball) pins a body to a parent at one of its sites and
releases at a time or at an angle; a spring is a dead-band spring between two
sites; a thruster pushes at a site along a body axis from a thrust-time table.
Only the `pairs` listed are sensed and gated (clearance, recontact, the safe
distance). Times are on the run's clock: t = 0 is the start of the run.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from sepmj.core.reference import Reference
from sepmj.core.schema import (
    Aero,
    Analysis,
    Correlation,
    Dispersion,
    Environment,
    Integration,
    Origin,
    Separation,
    Table1,
    Uncertainty,
    _nonneg,
    _pos,
    _range,
)
from sepmj.core.vparts import (  # noqa: F401 - the vehicle schema's names, as before
    JOINT_KINDS,
    NEVER_S,
    Joint,
    Parachute,
    Site,
    Spring,
    Thruster,
    WakePair,
    Weld,
)

SHAPES = ("cylinder", "shell", "sphere", "box")
NOSES = ("flat", "ellipsoid", "cone")


@dataclass(frozen=True, kw_only=True)
class Geometry:
    """A body's main dimensions, stated once: they generate its MuJoCo geoms and
    default sites (`sepmj.sim.nbody.build`).

    shape "cylinder": a body of revolution, length_m overall (nose included),
    with an optional nose of nose_length_m ("ellipsoid" or "cone") and `fins`
    fins of fin_span_m (beyond the body radius) by fin_chord_m at the aft end.
    "shell": a part of a thin cylindrical shell of diameter_m (its outer
    diameter), spanning arc_deg about the body's +y axis, in `segments` flat
    panels of thickness_m: a fairing half. "sphere": diameter_m (length_m is
    the diameter too). "box": length_m along x, diameter_m across.

    Attributes:
        shape: "cylinder", "shell", "sphere" or "box".
        length_m: overall length (nose included); a sphere's diameter.
        diameter_m: diameter (a shell's outer diameter; a box's width).
        nose: "flat", "ellipsoid" or "cone".
        nose_length_m: length of the nose.
        fins: number of fins at the aft end.
        fin_span_m: fin span beyond the body radius.
        fin_chord_m: fin chord.
        thickness_m: a shell's wall thickness.
        arc_deg: the arc a shell spans about the body's +y axis.
        segments: the flat panels a shell is made of.
        rgba: colour: red, green, blue, alpha in [0, 1].
        collision: false: drawn only (a parachute's canopy), no contact and no
            clearance.
    """

    shape: str = "cylinder"
    length_m: float = _pos()
    diameter_m: float = _pos()
    nose: str = "flat"
    nose_length_m: float = _nonneg(default=0.0)
    fins: int = 0
    fin_span_m: float = _nonneg(default=0.0)
    fin_chord_m: float = _nonneg(default=0.0)
    thickness_m: float = _pos(default=0.02)
    arc_deg: float = _range(10.0, 360.0, default=180.0)
    segments: int = 8
    rgba: Table1 = (0.8, 0.8, 0.82, 1.0)
    # false: drawn only (a parachute's canopy), no contact and no clearance
    collision: bool = True


@dataclass(frozen=True, kw_only=True)
class Placement:
    """Where the body's forward end sits in the stack frame at the start, m, and
    its roll about its own axis, deg.

    Attributes:
        x_m, y_m, z_m: the forward end's position in the stack frame at the start.
        roll_deg: roll about the body's own axis.
    """

    x_m: float = 0.0
    y_m: float = 0.0
    z_m: float = 0.0
    roll_deg: float = _range(-360.0, 360.0, default=0.0)


@dataclass(frozen=True, kw_only=True)
class BodyAero(Aero):
    """A body's aerodynamics: the tables of `schema.Aero` (against Mach and total
    incidence, body axes, axisymmetric; its fields, inherited) and/or constant
    coefficients.

    ref_area_m2 and ref_length_m default (0) from the body's diameter (its
    section and its diameter); moment_ref_m is a station (aft of the forward
    end). cd is a drag coefficient along the air-relative velocity, on top of
    the tables (a sphere needs only it). clp, cmq, cnr_const are constant damping
    derivatives per rad of p b / 2V, q c / 2V, r b / 2V, with b = ref_span_m and
    c = ref_chord_m (both default to ref_length_m), added to the tables' ones.

    Attributes:
        ref_area_m2: reference area (0: the body's section).
        ref_length_m: reference length (0: the body's diameter).
        moment_ref_m: the moment reference point's station, aft of the forward end.
        ref_span_m: b of the roll and yaw damping (0: ref_length_m).
        ref_chord_m: c of the pitch damping (0: ref_length_m).
        cd: drag coefficient along the air-relative velocity, on top of the tables.
        clp_const, cmq_const, cnr_const: constant damping derivatives per rad of p b /
            2V, q c / 2V, r b / 2V, added to the tables'.
    """

    ref_area_m2: float = _nonneg(default=0.0)
    ref_length_m: float = _nonneg(default=0.0)
    moment_ref_m: float = _nonneg(default=0.0)
    ref_span_m: float = _nonneg(default=0.0)
    ref_chord_m: float = _nonneg(default=0.0)
    cd: float = _nonneg(default=0.0)
    clp_const: float = 0.0
    cmq_const: float = 0.0
    cnr_const: float = 0.0


@dataclass(frozen=True, kw_only=True)
class Body:
    """One body: 6-DOF (a freejoint) or a 3-DOF point mass (three slides).

    Mass properties are about the CG in body axes; the CG is at station x_cg_m
    on the axis, offset (y_cg_m, z_cg_m) across it. A body without geometry has
    no collision geometry (it cannot be in a pair).

    Attributes:
        name: the body's name, unique: mechanisms, pairs, dispersions and --set use it.
        dof: 6: a rigid body (a freejoint); 3: a point mass.
        mass_kg: the body's mass.
        x_cg_m: the CG's station aft of the forward end.
        y_cg_m, z_cg_m: the CG's offset across the axis.
        ixx_kg_m2, iyy_kg_m2, izz_kg_m2: moments of inertia about the CG in body axes
            (6-DOF bodies).
    """

    name: str
    dof: int = 6
    mass_kg: float = _pos()
    x_cg_m: float = _nonneg(default=0.0)
    y_cg_m: float = 0.0
    z_cg_m: float = 0.0
    ixx_kg_m2: float = _nonneg(default=0.0)
    iyy_kg_m2: float = _nonneg(default=0.0)
    izz_kg_m2: float = _nonneg(default=0.0)
    geometry: Geometry | None = None
    placement: Placement = field(default_factory=Placement)
    aero: BodyAero | None = None


@dataclass(frozen=True, kw_only=True)
class Pair:
    """Two bodies whose separation is sensed and gated: d_rel between their
    CGs, the clearance between their collision geometry, recontact and the safe
    distance (0: the analysis' safe_distance_m), reached when safe_measure
    reaches it. Its name is "a-b".

    Attributes:
        a, b: the two bodies' names.
        safe_distance_m: the distance to reach (0: the analysis' safe_distance_m).
        safe_measure: what the safe distance applies to: "d_rel" (CG to CG) or
            "clearance" (surface to surface).
        d_rel_reference: the point of each body d_rel is measured from:
            "structure" (its CG as flown: a carrier's without its stowed
            parachutes) or "with_stowed" (a carrier's CG with its stowed
            parachutes in, as its mass properties are often given: the point
            fixed in the carrier where that CG is until ejection).
    """

    a: str
    b: str
    safe_distance_m: float = _nonneg(default=0.0)
    # What the safe distance applies to: "d_rel" (CG to CG, the paper's) or
    # "clearance" (surface to surface: large bodies whose CGs start metres apart).
    safe_measure: str = "d_rel"
    # Where on each body d_rel is measured: "structure" (its CG as flown) or
    # "with_stowed" (a carrier's CG with its stowed parachutes in: the paper's).
    d_rel_reference: str = "structure"

    @property
    def name(self) -> str:
        return f"{self.a}-{self.b}"


RATES_WRT = ("inertial", "earth")


@dataclass(frozen=True, kw_only=True)
class Geodetic:
    """The stack's start on the WGS-84 Earth (`environment.earth = "wgs84"`), as
    NASA's NESC check cases give it (`sepmj.physics.wgs84.initial_state`).

    The stack's CG is at geodetic (lat_deg, lon_deg, alt_m: the height above the
    ellipsoid along its normal) and moves at v_ned_m_s relative to the Earth, in
    local north-east-down. The stack frame's axes (x forward, y right, z down
    when level) are at euler_deg = (yaw, pitch, roll), 3-2-1, from local NED; the
    stack turns at rates_deg_s = (p, q, r) in its own axes, relative to inertial
    space or, with rates_wrt = "earth", to the Earth (the Earth's rate is then
    added).

    Attributes:
        lat_deg: geodetic latitude of the stack's CG.
        lon_deg: longitude of the stack's CG.
        alt_m: height above the ellipsoid, along its normal.
        v_ned_m_s: velocity relative to the Earth, in local north-east-down.
        euler_deg: the stack axes' (yaw, pitch, roll), 3-2-1 from local NED.
        rates_deg_s: the stack's rates (p, q, r) in its own axes.
        rates_wrt: "inertial" or "earth": what the rates are relative to.
    """

    lat_deg: float = _range(-90.0, 90.0)
    lon_deg: float = _range(-360.0, 360.0, default=0.0)
    alt_m: float
    v_ned_m_s: Table1 = (0.0, 0.0, 0.0)
    euler_deg: Table1 = (0.0, 0.0, 0.0)
    rates_deg_s: Table1 = (0.0, 0.0, 0.0)
    rates_wrt: str = "inertial"


@dataclass(frozen=True, kw_only=True)
class VehicleScenario:
    """A vehicle of any number of bodies (module docstring). Analysis times
    (`Analysis.times_after_release_s`, ...) are on the run's clock.

    Attributes:
        name: the scenario's name, shown in outputs, reports and recordings.
        description: one line saying what the scenario is.
    """

    name: str
    description: str
    bodies: tuple[Body, ...]
    pairs: tuple[Pair, ...] = ()
    sites: tuple[Site, ...] = ()
    welds: tuple[Weld, ...] = ()
    joints: tuple[Joint, ...] = ()
    springs: tuple[Spring, ...] = ()
    thrusters: tuple[Thruster, ...] = ()
    parachutes: tuple[Parachute, ...] = ()
    wakes: tuple[WakePair, ...] = ()
    # The start: [separation] on the flat Earth, [geodetic] on the WGS-84 one.
    separation: Separation | None = None
    geodetic: Geodetic | None = None
    environment: Environment = field(default_factory=Environment)
    integration: Integration = field(default_factory=Integration)
    analysis: Analysis = field(default_factory=Analysis)
    uncertainty: Uncertainty = field(default_factory=Uncertainty)
    dispersions: tuple[Dispersion, ...] = ()
    correlations: tuple[Correlation, ...] = ()
    reference: Reference | None = None
    origin: Origin = field(
        default_factory=Origin, compare=False, repr=False, metadata={"internal": True}
    )

    def body(self, name: str) -> Body:
        return next(b for b in self.bodies if b.name == name)

    @property
    def body_names(self) -> tuple[str, ...]:
        return tuple(b.name for b in self.bodies)
