"""What acts on and between a vehicle's bodies (`sepmj.core.vschema`, which
re-exports every name here): named sites, welds that release, hinge and ball
joints, springs, thrusters and parachutes, and the wakes between bodies.
Frozen dataclasses in SI units.
"""

from __future__ import annotations

from dataclasses import dataclass

from sepmj.core.schema import Table1, _nonneg, _pos, _range

JOINT_KINDS = ("hinge", "ball")
# A release time that never comes, s.
NEVER_S = 1.0e9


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

    While it holds, the face of covered_body (one of the two) that the other
    body covers feels no free stream: covered_body's table C_A is multiplied by
    covered_ca_factor (the paper's booster, whose forward face the payload
    covers in the clamped stack: base and fin drag only), in each world until
    its weld lets go, then the whole C_A acts. The factor is on the table's
    axial coefficient (after aero.ca_scale), not on a constant cd.

    Attributes:
        name: the weld's name (dispersions: welds.NAME.release_time_s).
        body_a, body_b: the two bodies held together.
        release_time_s: when it lets go.
        covered_body: the body whose face the other covers while the weld holds,
            body_a or body_b ("": none).
        covered_ca_factor: the fraction of covered_body's table C_A that acts while
            the weld holds (1: all of it).
    """

    name: str
    body_a: str
    body_b: str
    release_time_s: float = _nonneg(default=0.0)
    covered_body: str = ""
    covered_ca_factor: float = _range(0.0, 1.0, default=1.0)


@dataclass(frozen=True, kw_only=True)
class WakePair:
    """The far wake of a leading body on a trailing one (`sepmj.physics.wake`:
    Schlichting's wake of a body of revolution, the paper format's [aero.wake]).

    Every aerodynamic load of `follower` (its tables, its cd, its damping; a
    parachute's drag when the follower is a parachute's canopy) is multiplied by
    q_wake / q_inf read at follower_site, behind leader_site along the leader's
    air-relative velocity. The leader's wake has the diameter of its reference
    area, sqrt(4 S / pi), and its drag coefficient on it, the table's C_A (with
    ca_scale) plus cd, at the leader's Mach number; a parachute's canopy as the
    leader has the canopy's nominal diameter from its drag area S C_D and C_D0 =
    0.5, from line stretch on. The wake acts while no weld (nor a parachute's
    stowage) holds the two together. Wakes on one follower multiply. Its name,
    for dispersions, is "leader-follower".

    Attributes:
        leader: the leading body: a body with aerodynamics, or a parachute's canopy.
        follower: the trailing body: a body with aerodynamics, or a parachute's canopy.
        leader_site: the centre of the leader's base, a site of leader ("": its
            NAME_base site, the aft end on its axis; a 3-DOF body's CG).
        follower_site: where the follower reads the wake, a site of follower ("":
            its NAME_nose site, the forward end on its axis; a 3-DOF body's CG).
        beta: the mixing-length ratio l/b (Schlichting: 0.18).
        virtual_origin_diameters: the wake's origin behind the leader's base, in
            its base diameters.
        min_q_ratio: the floor of q_wake / q_inf.
        mach: the Mach grid of spread_factor.
        spread_factor: factor on the wake's half-width, against mach (1: the
            incompressible wake).
    """

    leader: str
    follower: str
    leader_site: str = ""
    follower_site: str = ""
    beta: float = _range(0.01, 1.0, default=0.18)
    virtual_origin_diameters: float = _nonneg(default=1.0)
    min_q_ratio: float = _range(0.0, 1.0, default=0.1)
    mach: Table1 = (0.0, 5.0)
    spread_factor: Table1 = (1.0, 1.0)

    @property
    def name(self) -> str:
        return f"{self.leader}-{self.follower}"


@dataclass(frozen=True, kw_only=True)
class Joint:
    """A hinge (or a ball) pinning `body` to `parent` at `site` (a site of body).

    A hinge turns about `axis` (body frame, normalised); a ball turns freely.
    It releases at release_time_s, or once the hinge angle reaches
    release_angle_deg (0: no angle release), whichever comes first. While
    engaged, a hinge's torque about its axis acts on body (and its reaction on
    the parent), at its angle theta (deg, the body's turn about the axis from
    the parent since the start) and rate theta' (rad/s):

        torque = torque_n_m + interp(theta, torque_angle_deg, torque_angle_n_m)
                 - stiffness_n_m_rad (theta - free_angle_deg) - damping_n_m_s_rad theta'

    (angles in the spring term in rad; the table held at its end values beyond
    its angles): a constant actuator, a torsional spring and damper, a measured
    torque-angle curve, or their sum. Engaged from t = 0 (engage_time_s: a weld
    usually holds it closed until then, and the torque waits for it).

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
        torque_n_m: constant torque about the axis on body while engaged (its
            reaction on the parent).
        stiffness_n_m_rad: the torsional spring's rate, N m/rad (0: no spring).
        free_angle_deg: the hinge angle at which the spring's torque is zero.
        damping_n_m_s_rad: the torsional damper's rate, N m s/rad (0: none).
        torque_angle_deg: a torque-angle table's angles, increasing (empty: no table).
        torque_angle_n_m: its torque at each angle, N m.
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
    stiffness_n_m_rad: float = _nonneg(default=0.0)
    free_angle_deg: float = _range(-180.0, 180.0, default=0.0)
    damping_n_m_s_rad: float = _nonneg(default=0.0)
    torque_angle_deg: Table1 = ()
    torque_angle_n_m: Table1 = ()

    @property
    def torque_law(self) -> bool:
        """Whether its torque depends on the angle or the rate (a spring, a
        damper or a table), not only the constant torque_n_m."""
        return bool(self.stiffness_n_m_rad or self.damping_n_m_s_rad or self.torque_angle_deg)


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
    """A force at a site along a body-frame direction, from a thrust law.

    Two laws, one per thruster, of tau = t - start_time_s (zero for tau < 0):

    * a table: thrust(t) = scale * interp(tau, time_s, thrust_n), zero before
      the table's first time and after its last;
    * an exponential tail-off (level_n > 0, no table), the paper case's
      residual thrust (`sepmj.physics.thrust.thrust_at`): thrust(t) = scale *
      level_n * exp(-max(tau - tail_off_start_s, 0) / tail_off_time_constant_s)
      while tau < cutoff_time_s, zero after.

    Retro-rockets, ullage and separation motors, and a stage's residual thrust,
    are thrusters.

    A thruster may burn propellant (propellant_kg > 0, part of its body's
    mass_kg): at a specific impulse isp_s (mass flow = thrust / (isp_s g0)),
    or at a mass flow mass_flow_kg_s (one value: constant while the law burns,
    from the table's first time to its last, or from tau = 0 to cutoff_time_s;
    or one value per time_s, interpolated as the thrust is); scale multiplies
    the mass flow as it does the thrust. The propellant sits at
    propellant_site (a site of body on its axis), with its own inertia about
    its CG (propellant_inertia_kg_m2, or a solid cylinder along the axis of
    propellant_diameter_m and propellant_length_m, or a point mass), which
    drains in proportion to its mass (a fixed shape of falling density). The
    body's mass, CG and inertia follow the propellant left (`sepmj.core.vpropellant`).

    Attributes:
        name: the thruster's name.
        body: the body it pushes.
        site: where the force acts, a site of body.
        direction: the force's direction in body's frame.
        time_s: the thrust table's times, s after start_time_s, increasing.
        thrust_n: the thrust at each time.
        start_time_s: when the law starts (tau = 0).
        scale: factor on the thrust (a dispersion handle; 0 turns it off).
        level_n: the exponential law's thrust before its tail-off, N (0: the
            table law).
        tail_off_start_s: tau at which the tail-off starts, s.
        tail_off_time_constant_s: its e-folding time, s.
        cutoff_time_s: tau from which the thrust is zero, s.
        propellant_kg: the propellant it burns, at the start, part of the body's
            mass_kg (0: none; the body's mass stays); varied per world, mass_kg
            stays and the dry mass takes the difference.
        isp_s: the specific impulse, s: mass flow = thrust / (isp_s g0) (0: not
            given; give it or mass_flow_kg_s).
        mass_flow_kg_s: the mass flow, kg/s: one value (constant while it burns)
            or one per time_s.
        propellant_site: where the propellant's CG sits, a site of body on its
            axis.
        propellant_inertia_kg_m2: the propellant's (Ixx, Iyy, Izz) about its own CG
            at full load, body axes (empty: a solid cylinder, or a point mass).
        propellant_diameter_m, propellant_length_m: a solid cylinder of propellant
            along the body axis, for its inertia (0: not a cylinder).
    """

    name: str
    body: str
    site: str
    direction: Table1 = (1.0, 0.0, 0.0)
    time_s: Table1 = ()
    thrust_n: Table1 = ()
    start_time_s: float = _nonneg(default=0.0)
    scale: float = _nonneg(default=1.0)
    level_n: float = _nonneg(default=0.0)
    tail_off_start_s: float = _nonneg(default=0.0)
    tail_off_time_constant_s: float = _pos(default=NEVER_S)
    cutoff_time_s: float = _pos(default=NEVER_S)
    propellant_kg: float = _nonneg(default=0.0)
    isp_s: float = _nonneg(default=0.0)
    mass_flow_kg_s: Table1 = ()
    propellant_site: str = ""
    propellant_inertia_kg_m2: Table1 = ()
    propellant_diameter_m: float = _nonneg(default=0.0)
    propellant_length_m: float = _nonneg(default=0.0)

    @property
    def exponential(self) -> bool:
        """Whether the law is the exponential tail-off (level_n > 0)."""
        return self.level_n > 0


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
        in_carrier_mass: the carrier's mass_kg, x_cg_m and inertia are those of
            the carrier with this parachute stowed inside (as a stage's mass
            properties are often given, and as the paper's Table 2 gives the
            payload's); the engine takes the parachute out at stowage_site
            (`sepmj.core.carried.structures`). False: they are the carrier's
            alone.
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
    in_carrier_mass: bool = False
