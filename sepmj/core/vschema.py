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

SHAPES = ("cylinder", "shell", "sphere", "box")
NOSES = ("flat", "ellipsoid", "cone")
JOINT_KINDS = ("hinge", "ball")
# A release time that never comes, s.
NEVER_S = 1.0e9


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
class Site:
    """A named point of a body: station x_m aft of its forward end, (y_m, z_m)
    across its axis, body frame, m.

    Attributes:
        name: the site's name, unique: mechanisms name it.
        body: the body it belongs to.
        x_m: its station, aft of the body's forward end.
        y_m, z_m: its offset across the body's axis.
    """

    name: str
    body: str
    x_m: float = 0.0
    y_m: float = 0.0
    z_m: float = 0.0


@dataclass(frozen=True, kw_only=True)
class Weld:
    """A clamp: body_a and body_b held as built until release_time_s.

    Attributes:
        name: the weld's name (dispersions: welds.NAME.release_time_s).
        body_a, body_b: the two bodies held together.
        release_time_s: when it lets go.
    """

    name: str
    body_a: str
    body_b: str
    release_time_s: float = _nonneg(default=0.0)


@dataclass(frozen=True, kw_only=True)
class Joint:
    """A hinge (or a ball) pinning `body` to `parent` at `site` (a site of body).

    A hinge turns about `axis` (body frame, normalised); a ball turns freely.
    It releases at release_time_s, or once the hinge angle reaches
    release_angle_deg (0: no angle release), whichever comes first. While
    engaged, torque_n_m acts about the axis on body (and its reaction on the
    parent): a hinge spring or actuator. Engaged from t = 0 (engage_time_s: a
    weld usually holds it closed until then, and the torque waits for it).

    Attributes:
        name: the joint's name.
        kind: "hinge" or "ball".
        body: the body pinned.
        parent: the body it is pinned to.
        site: the pin's site, a site of body.
        axis: the hinge axis in body's frame (normalised); a hinge needs one.
        engage_time_s: when the joint starts to act (and its torque with it).
        release_time_s: when it lets go (default: never).
        release_angle_deg: it lets go once the hinge angle reaches this (0: no angle
            release).
        torque_n_m: torque about the axis on body while engaged (its reaction on the
            parent).
    """

    name: str
    kind: str = "hinge"
    body: str
    parent: str
    site: str
    axis: Table1 = ()
    engage_time_s: float = _nonneg(default=0.0)
    release_time_s: float = _nonneg(default=NEVER_S)
    release_angle_deg: float = _range(0.0, 180.0, default=0.0)
    torque_n_m: float = 0.0


@dataclass(frozen=True, kw_only=True)
class Spring:
    """A separation spring or pusher between two sites: a dead-band spring that
    pushes while shorter than its free length (its length at the start plus
    compression_m) and never pulls.

    Attributes:
        name: the spring's name.
        site_a, site_b: the two sites it pushes apart.
        stiffness_n_m: the spring rate.
        compression_m: its free length is its length at the start plus this.
    """

    name: str
    site_a: str
    site_b: str
    stiffness_n_m: float = _pos()
    compression_m: float = _pos()


@dataclass(frozen=True, kw_only=True)
class Thruster:
    """A force at a site along a body-frame direction, from a thrust-time table.

    thrust(t) = scale * interp(t - start_time_s, time_s, thrust_n), zero before
    the table's first time and after its last. Retro-rockets, ullage and
    separation motors, and a stage's residual thrust, are thrusters.

    Attributes:
        name: the thruster's name.
        body: the body it pushes.
        site: where the force acts, a site of body.
        direction: the force's direction in body's frame.
        time_s: the thrust table's times, s after start_time_s, increasing.
        thrust_n: the thrust at each time.
        start_time_s: when the table starts.
        scale: factor on the thrust (a dispersion handle; 0 turns it off).
    """

    name: str
    body: str
    site: str
    direction: Table1 = (1.0, 0.0, 0.0)
    time_s: Table1 = ()
    thrust_n: Table1 = ()
    start_time_s: float = _nonneg(default=0.0)
    scale: float = _nonneg(default=1.0)


@dataclass(frozen=True, kw_only=True)
class Parachute:
    """The paper case's parachute on any body: bag, mortar, reefing, elastic riser.

    `body` is the bag and canopy, a 3-DOF body; stowed, it rides at
    stowage_site of its carrier (held there by a pin, so its mass moves with
    the carrier), wherever its placement says. At eject_time_s the pin lets go
    and the mortar throws it along mortar_direction (carrier frame) at
    mortar_speed_m_s relative to the carrier, the carrier taking the recoil.
    The riser, from attach_site to the canopy, pulls only beyond
    riser_length_m (stiffness, and damping at riser_damping_ratio of critical);
    the drag area follows `sepmj.physics.parachute.drag_area_at`: the bag until
    line stretch (the riser first taut), then reefed, then full from
    disreef_time_s, each filling as (t / t_fill)^fill_exponent.

    Attributes:
        name: the parachute's name.
        body: the 3-DOF body that is the bag and canopy.
        carrier: the body it is stowed in and thrown from.
        stowage_site: where it rides, a site of carrier.
        attach_site: where the riser is attached, a site of carrier.
        eject_time_s: when the mortar fires.
        mortar_speed_m_s: the ejection speed relative to the carrier.
        mortar_direction: the ejection direction in the carrier's frame.
        bag_cd_s_m2: drag area S·C_D of the bag, until line stretch.
        reefed_cd_s_m2: drag area of the reefed canopy.
        full_cd_s_m2: drag area of the full canopy.
        disreef_time_s: when the canopy is disreefed.
        reefed_fill_time_s, full_fill_time_s: fill times of the reefed and the full
            stage.
        fill_exponent: the drag area grows as (t / t_fill)^fill_exponent.
        cd_s_scale: factor on every drag area (a dispersion handle).
        riser_length_m: the riser's unstretched length; it pulls only beyond it.
        riser_stiffness_n_m: the riser's tension per metre of stretch.
        riser_damping_ratio: its damping, as a fraction of critical.
    """

    name: str
    body: str
    carrier: str
    stowage_site: str
    attach_site: str
    eject_time_s: float = _nonneg()
    mortar_speed_m_s: float = _nonneg()
    mortar_direction: Table1 = (-1.0, 0.0, 0.0)
    bag_cd_s_m2: float = _nonneg(default=0.0)
    reefed_cd_s_m2: float = _pos()
    full_cd_s_m2: float = _pos()
    disreef_time_s: float = _nonneg()
    reefed_fill_time_s: float = _pos(default=0.05)
    full_fill_time_s: float = _pos(default=0.25)
    fill_exponent: float = _range(0.5, 6.0, default=2.0)
    cd_s_scale: float = _pos(default=1.0)
    riser_length_m: float = _pos()
    riser_stiffness_n_m: float = _pos()
    riser_damping_ratio: float = _range(0.0, 2.0, default=0.1)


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
    """

    a: str
    b: str
    safe_distance_m: float = _nonneg(default=0.0)
    # What the safe distance applies to: "d_rel" (CG to CG, the paper's) or
    # "clearance" (surface to surface: large bodies whose CGs start metres apart).
    safe_measure: str = "d_rel"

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
