"""The scenario's schema: frozen, typed dataclasses in SI units, and dotted paths.

Every scalar float leaf can later be replaced by an `(N,)` array for a batch of N
worlds (see `sepmj.sim.engine`); the physics code is written so that floats and
arrays broadcast alike. `sepmj.core.scenario` loads and validates files into it.
"""

from __future__ import annotations

import dataclasses
import typing
from dataclasses import dataclass, field
from typing import Any

from sepmj.core.reference import Reference
from sepmj.core.sections import (  # noqa: F401 - the schema's names, as before
    EARTHS,
    INTEGRATORS,
    LAWS,
    Analysis,
    Correlation,
    Dispersion,
    Environment,
    Integration,
    Table1,
    Table2,
    Uncertainty,
    Wind,
    _nonneg,
    _pos,
    _range,
)


@dataclass(frozen=True, kw_only=True)
class Stage:
    """Mass properties of one stage (paper Table 2).

    x_cg_m is measured aft from the stage's forward end (its nose, or for the
    booster its forward face at the separation plane). Inertias are about the CG
    in body axes (x along the vehicle axis).

    Attributes:
        mass_kg: the stage's mass after separation.
        x_cg_m: the CG's station aft of the stage's forward end (the booster's: its
            forward face at the separation plane); it must lie inside the stage drawn in
            the MJCF.
        ixx_kg_m2, iyy_kg_m2, izz_kg_m2: moments of inertia about the CG in body axes (x
            along the axis).
    """

    mass_kg: float = _pos()
    x_cg_m: float = _pos()
    ixx_kg_m2: float = _pos()
    iyy_kg_m2: float = _pos()
    izz_kg_m2: float = _pos()


@dataclass(frozen=True, kw_only=True)
class Spring:
    """Separation spring, pushing only while compressed.

    Attributes:
        stiffness_n_m: the spring rate k.
        compression_m: how far the spring is compressed in the clamped stack: it pushes
            over this stroke, then stops.
    """

    stiffness_n_m: float = _pos()
    compression_m: float = _pos()


@dataclass(frozen=True, kw_only=True)
class Clamp:
    """Clamp band (weld) holding the stack until release.

    Attributes:
        release_time_s: when the clamp band lets go, s after the run's start.
        booster_ca_factor_clamped: the fraction of the booster's separated C_A that acts
            while its forward face is covered by the payload.
    """

    release_time_s: float = _nonneg(default=0.0)
    # Fraction of the booster's separated C_A that acts while its forward face is
    # still covered by the payload (base and fin drag only).
    booster_ca_factor_clamped: float = _range(0.0, 1.0, default=0.4)


@dataclass(frozen=True, kw_only=True)
class Separation:
    """State of the clamped stack at simulation start (t = 0).

    Position is in the launch-site frame (x downrange, y cross-range, z up); the
    stack axis is along the flight path unless an incidence is given.

    Attributes:
        altitude_m: altitude of the stack's CG at the start.
        mach: flight Mach number at the start.
        flight_path_angle_deg: angle of the velocity above the horizontal.
        heading_deg: direction of the velocity from the x (downrange) axis towards y.
        downrange_m, crossrange_m: the start's position in the launch-site frame.
        angle_of_attack_deg, sideslip_deg: the stack axis' incidence to the flight path.
        roll_rate_deg_s, pitch_rate_deg_s, yaw_rate_deg_s: body rates of the stack at
            the start.
    """

    altitude_m: float = _range(-1000.0, 80000.0)
    mach: float = _range(0.0, 10.0)
    flight_path_angle_deg: float = _range(-90.0, 90.0)
    heading_deg: float = _range(-180.0, 180.0)
    downrange_m: float = 0.0
    crossrange_m: float = 0.0
    angle_of_attack_deg: float = _range(-30.0, 30.0, default=0.0)
    sideslip_deg: float = _range(-30.0, 30.0, default=0.0)
    roll_rate_deg_s: float = 0.0
    pitch_rate_deg_s: float = 0.0
    yaw_rate_deg_s: float = 0.0


@dataclass(frozen=True, kw_only=True)
class Thrust:
    """Residual booster thrust along the booster axis, with tail-off.

    T(t) = level_n while t < tail_off_start_s, then
    level_n * exp(-(t - tail_off_start_s) / tail_off_time_constant_s);
    t is simulation time. Zero once t >= cutoff_time_s.

    Attributes:
        level_n: the residual thrust before its tail-off.
        tail_off_start_s: when the exponential tail-off starts (simulation time).
        tail_off_time_constant_s: the tail-off's time constant.
        cutoff_time_s: thrust is zero from this time on.
    """

    level_n: float = _nonneg()
    tail_off_start_s: float = _nonneg()
    tail_off_time_constant_s: float = _pos()
    cutoff_time_s: float = _pos(default=1.0e9)


@dataclass(frozen=True, kw_only=True)
class Parachute:
    """Parachute, bag and riser; S*C_D schedule after the paper's Eq. 5.7.

    Times on the paper's launch clock are converted with
    launch_clock_at_release_s: ejection at reefed_start_launch_s, disreef at
    full_start_launch_s.

    Attributes:
        mass_kg: mass of the bag and canopy, carried in the payload's mass until bag
            ejection.
        mortar_speed_m_s: the mortar's ejection speed, relative to the payload.
        bag_cd_s_m2: drag area S·C_D of the deployment bag, until line stretch.
        reefed_cd_s_m2: drag area S·C_D of the reefed canopy.
        full_cd_s_m2: drag area S·C_D of the full canopy, after disreef.
        cd_s_scale: factor on every drag area (a dispersion handle).
        launch_clock_at_release_s: the paper's launch clock at clamp release.
        reefed_start_launch_s: bag ejection and the reefed stage, on the launch clock.
        full_start_launch_s: disreef (full inflation), on the launch clock.
        reefed_fill_time_s, full_fill_time_s: fill times of the reefed and the full
            stage.
        fill_exponent: the drag area grows as (t / t_fill)^fill_exponent while a stage
            fills.
        riser_length_m: the unstretched length of the riser and suspension lines; the
            riser pulls only beyond it.
        riser_stiffness_n_m: the riser's tension per metre of stretch.
        riser_damping_ratio: the riser's damping, as a fraction of critical.
    """

    mass_kg: float = _pos()
    mortar_speed_m_s: float = _nonneg()
    bag_cd_s_m2: float = _nonneg()
    reefed_cd_s_m2: float = _pos()
    full_cd_s_m2: float = _pos()
    cd_s_scale: float = _pos(default=1.0)
    launch_clock_at_release_s: float = _nonneg()
    reefed_start_launch_s: float = _nonneg()
    full_start_launch_s: float = _nonneg()
    reefed_fill_time_s: float = _pos()
    full_fill_time_s: float = _pos()
    fill_exponent: float = _range(0.5, 6.0, default=1.0)
    riser_length_m: float = _pos()
    riser_stiffness_n_m: float = _pos()
    riser_damping_ratio: float = _range(0.0, 2.0, default=0.1)


@dataclass(frozen=True, kw_only=True)
class Aero:
    """Aerodynamic tables of one stage, body axes, axisymmetric.

    Coefficients against Mach (rows) and total incidence alpha_t (columns):
    ca (axial), cn (normal force in the incidence plane, opposing crossflow),
    cm (moment about the reference point in the incidence plane, negative is
    restoring). cmq and clp are damping derivatives per rad against Mach; cl0 a
    roll-driving coefficient (fin cant) against Mach. The moment reference point
    is moment_ref_m aft of the stage's forward end.

    Attributes:
        ref_area_m2: the coefficients' reference area.
        ref_length_m: the reference length of moments and damping derivatives.
        moment_ref_m: the moment reference point's station, aft of the stage's forward
            end.
        mach: the tables' Mach grid (rows), strictly increasing.
        alpha_deg: the tables' total-incidence grid (columns), strictly increasing.
        ca: axial force coefficient C_A, one row per Mach, one column per incidence.
        cn: normal force coefficient C_N in the incidence plane, same grid.
        cm: moment coefficient C_m about the reference point in the incidence plane,
            same grid; negative is restoring.
        cmq: pitch-damping derivative C_mq per rad, against mach.
        clp: roll-damping derivative C_lp per rad, against mach.
        cl0: roll-driving coefficient (fin cant), against mach.
        ca_scale: factor on C_A (a dispersion handle).
        table_csv: read the tables from this long-format CSV file instead, relative to
            the scenario file (`sepmj.core.aerocsv`).
    """

    ref_area_m2: float = _pos()
    ref_length_m: float = _pos()
    moment_ref_m: float = _nonneg()
    mach: Table1 = ()
    alpha_deg: Table1 = ()
    ca: Table2 = ()
    cn: Table2 = ()
    cm: Table2 = ()
    cmq: Table1 = ()
    clp: Table1 = ()
    cl0: Table1 = ()
    ca_scale: float = _pos(default=1.0)
    # The tables from a long-format CSV file instead (`sepmj.core.aerocsv`); its
    # absolute path once loaded.
    table_csv: str = ""


@dataclass(frozen=True, kw_only=True)
class Wake:
    """Proximity aerodynamics: the far wake of a leading body (`sepmj.physics.wake`).

    With enabled, each effect switched on scales a trailing body's aerodynamic
    load by q_wake/q_inf at its point: the booster's loads behind the payload
    (after clamp release) and behind the canopy (after line stretch), the
    parachute's drag behind the payload. Two wakes multiply. beta is the
    mixing-length ratio l/b (Schlichting: 0.18); virtual_origin_diameters moves
    the wake's origin behind the base, in the leading body's base diameters;
    min_q_ratio floors the ratio; spread_factor (against mach) multiplies the
    wake's half-width, 1 for the incompressible wake.

    Attributes:
        enabled: turn proximity aerodynamics on.
        booster_behind_payload: the booster's loads in the payload's wake, after clamp
            release.
        booster_behind_chute: the booster's loads in the canopy's wake, after line
            stretch.
        chute_behind_payload: the parachute's drag in the payload's wake.
        beta: the mixing-length ratio l/b (Schlichting: 0.18).
        virtual_origin_diameters: the wake's origin behind the leading body's base, in
            base diameters.
        min_q_ratio: the floor of q_wake / q_inf.
        mach: the Mach grid of spread_factor.
        spread_factor: factor on the wake's half-width, against mach (1: the
            incompressible wake).
    """

    enabled: bool = False
    booster_behind_payload: bool = True
    booster_behind_chute: bool = True
    chute_behind_payload: bool = True
    beta: float = _range(0.01, 1.0, default=0.18)
    virtual_origin_diameters: float = _nonneg(default=1.0)
    min_q_ratio: float = _range(0.0, 1.0, default=0.1)
    mach: Table1 = (0.0, 5.0)
    spread_factor: Table1 = (1.0, 1.0)


@dataclass(frozen=True, kw_only=True)
class AeroSet:
    """The aerodynamics: each stage's tables, and the proximity (wake) model."""

    booster: Aero
    payload: Aero
    wake: Wake = field(default_factory=Wake)


@dataclass(frozen=True)
class Origin:
    """Where a loaded scenario came from, for messages about it found later
    (e.g. when the MJCF is loaded): not a TOML key, not compared.

    Attributes:
        file: the scenario file as given to `scenario.load`.
        overrides: the --set "section.key=value" strings applied to it.
        vehicle_format: the file is in the vehicle format (`[[bodies]]`) and this
            is its two-stage form (`sepmj.core.twostage`): its overrides and any
            change to it are written in the vehicle's paths.
    """

    file: str = "<dict>"
    overrides: tuple[str, ...] = ()
    vehicle_format: bool = False


@dataclass(frozen=True, kw_only=True)
class Scenario:
    """The booster / payload / parachute format of the paper case: two 6-DOF stages
    and a 3-DOF parachute on an elastic riser.

    Attributes:
        name: the scenario's name, shown in outputs, reports and recordings.
        description: one line saying what the scenario is.
        mjcf: the MJCF model: the packaged "scene.xml", or a file relative to the
            scenario file.
    """

    name: str
    description: str
    booster: Stage
    payload: Stage
    spring: Spring
    clamp: Clamp
    separation: Separation
    thrust: Thrust
    parachute: Parachute
    aero: AeroSet
    environment: Environment = field(default_factory=Environment)
    integration: Integration = field(default_factory=Integration)
    analysis: Analysis = field(default_factory=Analysis)
    uncertainty: Uncertainty = field(default_factory=Uncertainty)
    dispersions: tuple[Dispersion, ...] = ()
    correlations: tuple[Correlation, ...] = ()
    mjcf: str = "scene.xml"
    reference: Reference | None = None
    origin: Origin = field(
        default_factory=Origin, compare=False, repr=False, metadata={"internal": True}
    )

    @property
    def ejection_after_release_s(self) -> float:
        p = self.parachute
        return p.reefed_start_launch_s - p.launch_clock_at_release_s

    @property
    def disreef_after_release_s(self) -> float:
        p = self.parachute
        return p.full_start_launch_s - p.launch_clock_at_release_s


# ----------------------------------------------------------------------------
# Leaves, for dispersions and batches


def scalar_paths(obj: Any = Scenario, prefix: str = "") -> list[str]:
    """Dotted paths of every float leaf of the Scenario tree (sorted)."""
    cls = obj if isinstance(obj, type) else type(obj)
    hints = typing.get_type_hints(cls)
    out: list[str] = []
    for f in dataclasses.fields(cls):
        tp = hints[f.name]
        if dataclasses.is_dataclass(tp):
            out += scalar_paths(tp, prefix + f.name + ".")
        elif tp is float:
            out.append(prefix + f.name)
    return sorted(out)


def get_path(sc: Any, path: str) -> Any:
    """The value at a dotted path."""
    node = sc
    for s in path.split("."):
        node = getattr(node, s)
    return node


def replace_path(sc: Any, path: str, value: Any) -> Any:
    """A copy of a (frozen) dataclass tree with the leaf at `path` replaced."""
    head, _, rest = path.partition(".")
    if not rest:
        return dataclasses.replace(sc, **{head: value})
    return dataclasses.replace(sc, **{head: replace_path(getattr(sc, head), rest, value)})
