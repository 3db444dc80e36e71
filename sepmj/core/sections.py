"""The sections both scenario formats share: the environment (wind, Earth
model), the integration, the analysis, and the uncertainty (dispersions,
correlations), with the field helpers that carry their bounds.

Frozen, typed dataclasses in SI units, as in `sepmj.core.schema` (which
re-exports every name here) and `sepmj.core.vschema`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

Table1 = tuple[float, ...]
Table2 = tuple[tuple[float, ...], ...]


def _pos(**kw: Any) -> Any:
    """A float field that must be > 0."""
    return field(metadata={"check": "positive"}, **kw)


def _nonneg(**kw: Any) -> Any:
    """A float field that must be >= 0."""
    return field(metadata={"check": "nonnegative"}, **kw)


def _range(lo: float, hi: float, **kw: Any) -> Any:
    """A float field that must lie in [lo, hi]."""
    return field(metadata={"check": ("range", lo, hi)}, **kw)


@dataclass(frozen=True, kw_only=True)
class Wind:
    """Horizontal wind against altitude; direction is where it blows FROM.

    direction_from_deg is a compass bearing (0 = north, 90 = east).

    Attributes:
        altitude_m: the profile's altitude grid, strictly increasing.
        speed_m_s: horizontal wind speed at each altitude.
        direction_from_deg: the compass bearing the wind blows from, at each altitude.
    """

    altitude_m: Table1 = (0.0, 20000.0)
    speed_m_s: Table1 = (0.0, 0.0)
    direction_from_deg: Table1 = (0.0, 0.0)


@dataclass(frozen=True, kw_only=True)
class Environment:
    """Switches for each environment effect, and the launch site.

    earth: "flat" is the spherical US76 Earth seen from the rotating launch-site
    frame (the paper case's, and the default); "wgs84" is the rotating WGS-84
    ellipsoid with J2 gravity, integrated in the Earth-centred inertial frame
    (`sepmj.physics.wgs84`; vehicle scenarios only, started from `[geodetic]`).
    On the WGS-84 Earth latitude_deg and azimuth_deg are not used (the start's
    place is `[geodetic]`), the air is still (wind must be false) and the Earth
    always turns (earth_rotation must be true); gravity switches J2 gravity.

    Attributes:
        earth: the Earth model: "flat" or "wgs84" (above).
        atmosphere: false: no air, so no aerodynamic loads.
        atmosphere_model: "us76" (US Standard Atmosphere 1976) or "constant".
        constant_density_kg_m3: the air density of the "constant" atmosphere.
        constant_temperature_k: the air temperature of the "constant" atmosphere (its
            speed of sound).
        gravity: gravity on.
        earth_rotation: the Coriolis and centrifugal terms of the turning Earth on.
        wind: the wind profile on.
        latitude_deg: the launch site's latitude.
        azimuth_deg: the compass bearing of the launch-site frame's x axis (downrange).
    """

    earth: str = "flat"
    atmosphere: bool = True
    # "us76" (US Standard Atmosphere 1976) or "constant" (the two values below,
    # at every altitude: for closed-form checks and wind-tunnel-like cases).
    atmosphere_model: str = "us76"
    constant_density_kg_m3: float = _pos(default=1.225)
    constant_temperature_k: float = _pos(default=288.15)
    gravity: bool = True
    earth_rotation: bool = True
    wind: bool = True
    latitude_deg: float = _range(-90.0, 90.0, default=35.0)
    azimuth_deg: float = _range(-360.0, 360.0, default=0.0)
    wind_profile: Wind = field(default_factory=Wind)


@dataclass(frozen=True, kw_only=True)
class Integration:
    """How the equations of motion are stepped.

    Attributes:
        timestep_s: MuJoCo's time step.
        integrator: MuJoCo's integrator: one of euler, implicitfast, implicit, rk4.
        engine: which engine flies it (`sepmj.core.twostage`): "auto" (the
            two-stage engine if it can fly the scenario exactly, else the general
            one), "two-stage" (it, or an error saying why not) or "general" (the
            vehicle format only).
    """

    timestep_s: float = _range(1e-5, 0.01, default=0.001)
    integrator: str = "euler"
    engine: str = "auto"


@dataclass(frozen=True, kw_only=True)
class Analysis:
    """Critical times (after clamp release), recording settings, and how strict a run is.

    Attributes:
        times_after_release_s: the critical times at which outputs are reported and
            statistics taken, s after clamp release.
        end_after_release_s: when the run ends, s after clamp release.
        safe_distance_m: the distance the stages must reach (d_rel, CG to CG).
        trace_interval_s: the sampling interval of recordings, plots and trajectories.
        recontact_threshold_m: clearance at or below this, after the stages first
            opened, is recontact.
        clearance_windows_s: windows [t0, t1] after release over which the minimum
            clearance is measured.
        reach_distances_m: distances whose first-reach time is measured (the safe
            distance always is).
        strict_tables: true: a run that queried a table outside its grid is an error,
            not a warning.
        times_relative_to: a vehicle's clock of times_after_release_s and
            clearance_windows_s: "run" (t = 0 the run's start) or "open" (after
            each pair's own opening, once no mechanism joins its bodies). The
            booster / payload format takes "run" only (its clock starts at the
            clamp release).
    """

    times_after_release_s: Table1 = (0.6, 3.0)
    end_after_release_s: float = _pos(default=3.0)
    safe_distance_m: float = _pos(default=15.0)
    trace_interval_s: float = _pos(default=0.005)
    # Clearance below this is reported as recontact (contact solver margin).
    recontact_threshold_m: float = _nonneg(default=0.0)
    # Windows [t0, t1] after release over which the minimum clearance is measured.
    clearance_windows_s: Table2 = ()
    # Distances whose first-reach time is measured (the safe distance always is), m.
    reach_distances_m: Table1 = ()
    # A table queried outside its grid (aerodynamic Mach or incidence, wind
    # altitude, wake Mach) is held at its end value; true makes a run that did
    # so an error instead of a warning (`sepmj.sim.tablerange`, --strict-tables).
    strict_tables: bool = False
    # A vehicle's clock of the analysis times and windows: "run" or "open"
    # (after each pair's own opening; `sepmj.sim.nbody.watch`).
    times_relative_to: str = "run"


LAWS = ("normal", "truncnormal", "uniform")


@dataclass(frozen=True, kw_only=True)
class Dispersion:
    """One uncertain parameter: where it lives, its law and its spread.

    Spread is given by exactly one of: three_sigma / three_sigma_pct (normal and
    truncated normal: the +-3 sigma range, absolute or in % of the nominal) or
    half_width / half_width_pct (uniform). A truncated normal is cut at
    +-truncate_sigma sigma. nominal defaults to the scenario's value at path.
    source says where the law and spread come from (shown in the compare
    report's dispersion table).

    Attributes:
        path: the dotted path of the numeric scenario key dispersed.
        law: "normal", "truncnormal" or "uniform".
        label: its name in tables and figures (default: the path).
        nominal: the law's centre (default: the scenario's value at path).
        three_sigma: normal laws: the ±3σ range, in the key's unit.
        three_sigma_pct: normal laws: the ±3σ range, in % of the nominal.
        half_width: uniform: the half-width, in the key's unit.
        half_width_pct: uniform: the half-width, in % of the nominal.
        truncate_sigma: truncnormal: cut at ± this many σ.
        source: where the law and spread come from (the compare report's dispersion
            table).
    """

    path: str
    law: str = "normal"
    label: str = ""
    nominal: float | None = None
    three_sigma: float | None = None
    three_sigma_pct: float | None = None
    half_width: float | None = None
    half_width_pct: float | None = None
    truncate_sigma: float = _pos(default=3.0)
    source: str = ""


@dataclass(frozen=True, kw_only=True)
class Correlation:
    """Correlation coefficient between two dispersed parameters (Gaussian copula).

    Attributes:
        a, b: the paths of two dispersed parameters.
        rho: their correlation coefficient, through a Gaussian copula.
    """

    a: str
    b: str
    rho: float = _range(-1.0, 1.0)


@dataclass(frozen=True, kw_only=True)
class Uncertainty:
    """The dispersions of a campaign, and its Monte Carlo defaults.

    Attributes:
        mc_runs: Monte Carlo samples when `sepmj mc` is given no --runs; at least 1.
        seed: the campaign seed when none is given (sample i draws from
            Philox(seed, i)); at least 0.
        chunk_size: samples per batch, one task each; at least 1.
    """

    mc_runs: int = 20000
    seed: int = 20261213
    chunk_size: int = 1000


INTEGRATORS = ("euler", "implicitfast", "implicit", "rk4")
EARTHS = ("flat", "wgs84")
"""The Earth models of `Environment.earth`."""
