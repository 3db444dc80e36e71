"""Scenario files: TOML into frozen, typed, validated dataclasses (SI units).

A scenario is the single source of every number a run uses. The packaged default
is the seed paper's case (`sepmj/scenarios/paper.toml`). Loading is strict:

* an unknown key, a wrong type, a missing required key, a NaN or infinity, a
  non-physical value (mass <= 0, stroke <= 0, inertia violating the triangle
  inequality, tables not strictly increasing) each raise `ScenarioError` naming the
  file, the dotted key and the reason;
* `--set section.key=value` overrides go through the same checks.

Every scalar float leaf can later be replaced by an `(N,)` array for a batch of N
worlds (see `sepmj.sim.engine`); the physics code is written so that floats and
arrays broadcast alike.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
import types
import typing
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from sepmj.core.errors import ScenarioError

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
class Stage:
    """Mass properties of one stage (paper Table 2).

    x_cg_m is measured aft from the stage's forward end (its nose, or for the
    booster its forward face at the separation plane). Inertias are about the CG
    in body axes (x along the vehicle axis).
    """

    mass_kg: float = _pos()
    x_cg_m: float = _pos()
    ixx_kg_m2: float = _pos()
    iyy_kg_m2: float = _pos()
    izz_kg_m2: float = _pos()


@dataclass(frozen=True, kw_only=True)
class Spring:
    """Separation spring, pushing only while compressed."""

    stiffness_n_m: float = _pos()
    compression_m: float = _pos()


@dataclass(frozen=True, kw_only=True)
class Clamp:
    """Clamp band (weld) holding the stack until release."""

    release_time_s: float = _nonneg(default=0.0)
    # Fraction of the booster's separated C_A that acts while its forward face is
    # still covered by the payload (base and fin drag only).
    booster_ca_factor_clamped: float = _range(0.0, 1.0, default=0.4)


@dataclass(frozen=True, kw_only=True)
class Separation:
    """State of the clamped stack at simulation start (t = 0).

    Position is in the launch-site frame (x downrange, y cross-range, z up); the
    stack axis is along the flight path unless an incidence is given.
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


@dataclass(frozen=True, kw_only=True)
class AeroSet:
    booster: Aero
    payload: Aero


@dataclass(frozen=True, kw_only=True)
class Wind:
    """Horizontal wind against altitude; direction is where it blows FROM.

    direction_from_deg is a compass bearing (0 = north, 90 = east).
    """

    altitude_m: Table1 = (0.0, 20000.0)
    speed_m_s: Table1 = (0.0, 0.0)
    direction_from_deg: Table1 = (0.0, 0.0)


@dataclass(frozen=True, kw_only=True)
class Environment:
    """Switches for each environment effect, and the launch site."""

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
    timestep_s: float = _range(1e-5, 0.01, default=0.001)
    integrator: str = "euler"


@dataclass(frozen=True, kw_only=True)
class Analysis:
    """Critical times (after clamp release) and recording settings."""

    times_after_release_s: Table1 = (0.6, 3.0)
    end_after_release_s: float = _pos(default=3.0)
    safe_distance_m: float = _pos(default=15.0)
    trace_interval_s: float = _pos(default=0.005)
    # Clearance below this is reported as recontact (contact solver margin).
    recontact_threshold_m: float = _nonneg(default=0.0)


LAWS = ("normal", "truncnormal", "uniform")


@dataclass(frozen=True, kw_only=True)
class Dispersion:
    """One uncertain parameter: where it lives, its law and its spread.

    Spread is given by exactly one of: three_sigma / three_sigma_pct (normal and
    truncated normal: the +-3 sigma range, absolute or in % of the nominal) or
    half_width / half_width_pct (uniform). A truncated normal is cut at
    +-truncate_sigma sigma. nominal defaults to the scenario's value at path.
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


@dataclass(frozen=True, kw_only=True)
class Correlation:
    """Correlation coefficient between two dispersed parameters (Gaussian copula)."""

    a: str
    b: str
    rho: float = _range(-1.0, 1.0)


@dataclass(frozen=True, kw_only=True)
class Uncertainty:
    """The dispersions of a campaign, and its Monte Carlo defaults."""

    mc_runs: int = 20000
    seed: int = 20261213
    chunk_size: int = 1000


@dataclass(frozen=True, kw_only=True)
class Scenario:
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

    @property
    def ejection_after_release_s(self) -> float:
        p = self.parachute
        return p.reefed_start_launch_s - p.launch_clock_at_release_s

    @property
    def disreef_after_release_s(self) -> float:
        p = self.parachute
        return p.full_start_launch_s - p.launch_clock_at_release_s


INTEGRATORS = ("euler", "implicitfast", "implicit", "rk4")

# ----------------------------------------------------------------------------
# Loading


def packaged_scenario_path(name: str = "paper") -> Path:
    """Path of a scenario shipped inside the package."""
    return Path(str(resources.files("sepmj") / "scenarios" / f"{name}.toml"))


def copy_inputs(
    path: str | Path | None, sc: Scenario, overrides: typing.Sequence[str]
) -> tuple[Path, tuple[str, ...]]:
    """What a campaign or sweep directory keeps to rebuild sc from its own copy.

    Args:
        path: the scenario file given (None: the packaged paper case).
        sc: that file loaded with `overrides`.
        overrides: the --set overrides applied.

    Returns:
        (the file to copy, the overrides to record). A model found next to the
        original file is pinned by its absolute path, since the copy lives
        elsewhere.
    """
    src = packaged_scenario_path() if path is None else Path(path)
    ov = list(overrides)
    if Path(sc.mjcf).is_absolute():
        ov.append(f'mjcf="{sc.mjcf}"')
    return src, tuple(ov)


def load(path: str | Path | None = None, overrides: typing.Sequence[str] = ()) -> Scenario:
    """Load, override and validate a scenario.

    Args:
        path: a TOML file; None for the packaged paper case.
        overrides: "section.key=value" strings; value is parsed as TOML, else a string.

    Raises:
        ScenarioError: naming the file, the key and the reason.
    """
    p = packaged_scenario_path() if path is None else Path(path)
    fname = str(p)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError(fname, "", "file not found") from None
    except IsADirectoryError:
        raise ScenarioError(fname, "", "is a directory, not a TOML file") from None
    except (OSError, UnicodeDecodeError) as e:
        raise ScenarioError(fname, "", f"cannot be read ({e})") from None
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ScenarioError(fname, "", f"malformed TOML: {e}") from None
    for item in overrides:
        apply_override(raw, item)
    mj = raw.get("mjcf")
    if isinstance(mj, str) and not Path(mj).is_absolute() and (p.parent / mj).is_file():
        raw["mjcf"] = str((p.parent / mj).resolve())  # relative to the scenario file
    try:
        return from_dict(raw, fname)
    except ScenarioError as e:
        for item in overrides:
            key = item.partition("=")[0].strip()
            if e.key == key or e.key.startswith(key + "."):
                raise ScenarioError(f"--set {item.strip()} (on {fname})", e.key, e.reason) from None
        raise


def apply_override(raw: dict, item: str) -> None:
    """Apply one "a.b.c=value" override to a raw TOML dict, in place."""
    if "=" not in item:
        raise ScenarioError("--set", item, "expected section.key=value")
    key, _, value = item.partition("=")
    key = key.strip()
    parts = key.split(".")
    if not key or any(not s for s in parts):
        raise ScenarioError("--set", key, "expected a dotted key such as booster.mass_kg")
    try:
        parsed = tomllib.loads(f"v = {value}")["v"]
    except tomllib.TOMLDecodeError:
        parsed = value
    node = raw
    for s in parts[:-1]:
        nxt = node.setdefault(s, {})
        if not isinstance(nxt, dict):
            raise ScenarioError("--set", key, f"'{s}' is a value, not a section")
        node = nxt
    node[parts[-1]] = parsed


def from_dict(raw: dict, fname: str = "<dict>") -> Scenario:
    """Build and validate a Scenario from a raw (TOML-shaped) dict."""
    sc = _build(Scenario, raw, "", fname)
    _validate(sc, fname)
    return sc


def _type_name(tp: Any) -> str:
    return {
        float: "a number",
        int: "an integer",
        bool: "true or false",
        str: "a string",
        Table1: "an array of numbers",
        Table2: "an array of arrays of numbers",
    }.get(tp, getattr(tp, "__name__", str(tp)))


def _convert(tp: Any, value: Any, key: str, fname: str) -> Any:
    if typing.get_origin(tp) is types.UnionType and type(None) in typing.get_args(tp):
        inner = [a for a in typing.get_args(tp) if a is not type(None)][0]
        return _convert(inner, value, key, fname)
    bad = ScenarioError(fname, key, f"expected {_type_name(tp)}, got {value!r}")
    if tp is bool:
        if not isinstance(value, bool):
            raise bad
        return value
    if tp is str:
        if not isinstance(value, str):
            raise bad
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise bad
        return value
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise bad
        v = float(value)
        if not math.isfinite(v):
            raise ScenarioError(fname, key, f"must be finite, got {value!r}")
        return v
    if tp == Table1:
        if not isinstance(value, list):
            raise bad
        return tuple(_convert(float, v, f"{key}[{i}]", fname) for i, v in enumerate(value))
    if tp == Table2:
        if not isinstance(value, list) or not all(isinstance(r, list) for r in value):
            raise bad
        return tuple(_convert(Table1, r, f"{key}[{i}]", fname) for i, r in enumerate(value))
    raise TypeError(tp)  # pragma: no cover - a programming error


def _build(cls: type, raw: Any, prefix: str, fname: str) -> Any:
    if not isinstance(raw, dict):
        raise ScenarioError(fname, prefix.rstrip("."), f"expected a table (section), got {raw!r}")
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(raw) - set(fields))
    if unknown:
        key = prefix + unknown[0]
        import difflib

        close = difflib.get_close_matches(unknown[0], list(fields), n=1)
        hint = f"; did you mean '{close[0]}'?" if close else ""
        raise ScenarioError(fname, key, f"unknown key{hint} (known: {', '.join(fields)})")
    kwargs = {}
    for name, f in fields.items():
        key = prefix + name
        tp = hints[name]
        if name not in raw:
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                raise ScenarioError(fname, key, "required key is missing")
            continue
        value = raw[name]
        if typing.get_origin(tp) is tuple and dataclasses.is_dataclass(typing.get_args(tp)[0]):
            if not isinstance(value, list):
                raise ScenarioError(fname, key, "expected an array of tables ([[...]])")
            item = typing.get_args(tp)[0]
            kwargs[name] = tuple(
                _build(item, v, f"{key}[{i}].", fname) for i, v in enumerate(value)
            )
        elif dataclasses.is_dataclass(tp):
            kwargs[name] = _build(tp, value, key + ".", fname)
        else:
            kwargs[name] = _convert(tp, value, key, fname)
            _check(f, kwargs[name], key, fname)
    return cls(**kwargs)


def _check(f: dataclasses.Field, v: Any, key: str, fname: str) -> None:
    check = f.metadata.get("check")
    if check is None:
        return
    if check == "positive" and not v > 0:
        raise ScenarioError(fname, key, f"must be > 0, got {v!r}")
    if check == "nonnegative" and not v >= 0:
        raise ScenarioError(fname, key, f"must be >= 0, got {v!r}")
    if isinstance(check, tuple) and check[0] == "range":
        lo, hi = check[1], check[2]
        if not lo <= v <= hi:
            raise ScenarioError(fname, key, f"must lie in [{lo}, {hi}], got {v!r}")


def _increasing(seq: Table1) -> bool:
    return all(b > a for a, b in zip(seq, seq[1:], strict=False))


def _validate(sc: Scenario, fname: str) -> None:
    """Cross-field checks that a single field's range cannot express."""
    for sname in ("booster", "payload"):
        st: Stage = getattr(sc, sname)
        i = (st.ixx_kg_m2, st.iyy_kg_m2, st.izz_kg_m2)
        for a, b, c, ax in ((0, 1, 2, "izz"), (1, 2, 0, "ixx"), (0, 2, 1, "iyy")):
            if i[a] + i[b] < i[c]:
                raise ScenarioError(
                    fname,
                    f"{sname}.{ax}_kg_m2",
                    "principal inertias violate the triangle inequality "
                    f"(Ixx={i[0]}, Iyy={i[1]}, Izz={i[2]}): no rigid body has them",
                )
    if sc.parachute.mass_kg >= sc.payload.mass_kg:
        raise ScenarioError(fname, "parachute.mass_kg", "must be less than payload.mass_kg")
    if sc.environment.atmosphere_model not in ("us76", "constant"):
        raise ScenarioError(fname, "environment.atmosphere_model", 'must be "us76" or "constant"')
    if sc.integration.integrator not in INTEGRATORS:
        raise ScenarioError(
            fname, "integration.integrator", f"must be one of {', '.join(INTEGRATORS)}"
        )
    p = sc.parachute
    if not p.reefed_start_launch_s > p.launch_clock_at_release_s:
        raise ScenarioError(
            fname, "parachute.reefed_start_launch_s", "bag ejection must come after clamp release"
        )
    if not p.full_start_launch_s > p.reefed_start_launch_s:
        raise ScenarioError(
            fname, "parachute.full_start_launch_s", "full inflation must come after reefed"
        )
    a = sc.analysis
    if not a.times_after_release_s:
        raise ScenarioError(fname, "analysis.times_after_release_s", "needs at least one time")
    if not _increasing(a.times_after_release_s) or a.times_after_release_s[0] <= 0:
        raise ScenarioError(
            fname, "analysis.times_after_release_s", "must be positive and strictly increasing"
        )
    if a.times_after_release_s[-1] > a.end_after_release_s:
        raise ScenarioError(
            fname, "analysis.end_after_release_s", "must not come before the last analysis time"
        )
    for sname in ("booster", "payload"):
        _validate_aero(getattr(sc.aero, sname), f"aero.{sname}", fname)
    _validate_dispersions(sc, fname)
    w = sc.environment.wind_profile
    wk = "environment.wind_profile"
    n = len(w.altitude_m)
    if n < 2 or not _increasing(w.altitude_m):
        raise ScenarioError(fname, f"{wk}.altitude_m", "needs >= 2 strictly increasing values")
    for k in ("speed_m_s", "direction_from_deg"):
        if len(getattr(w, k)) != n:
            raise ScenarioError(fname, f"{wk}.{k}", f"needs {n} values, one per altitude")
    if any(s < 0 for s in w.speed_m_s):
        raise ScenarioError(fname, f"{wk}.speed_m_s", "wind speeds must be >= 0")


def _validate_dispersions(sc: Scenario, fname: str) -> None:
    known = set(scalar_paths())
    seen: set[str] = set()
    u = sc.uncertainty
    if u.mc_runs < 1:
        raise ScenarioError(fname, "uncertainty.mc_runs", "must be >= 1")
    if u.chunk_size < 1:
        raise ScenarioError(fname, "uncertainty.chunk_size", "must be >= 1")
    if u.seed < 0:
        raise ScenarioError(fname, "uncertainty.seed", "must be >= 0")
    for i, d in enumerate(sc.dispersions):
        key = f"dispersions[{i}]"
        if d.path not in known:
            close = [p for p in known if p.endswith(d.path.split(".")[-1])][:1]
            hint = f"; did you mean '{close[0]}'?" if close else ""
            raise ScenarioError(fname, f"{key}.path", f"'{d.path}' is not a numeric key{hint}")
        if d.path in seen:
            raise ScenarioError(fname, f"{key}.path", f"'{d.path}' is dispersed twice")
        seen.add(d.path)
        if d.law not in LAWS:
            raise ScenarioError(fname, f"{key}.law", f"must be one of {', '.join(LAWS)}")
        spreads = {
            k: getattr(d, k)
            for k in ("three_sigma", "three_sigma_pct", "half_width", "half_width_pct")
            if getattr(d, k) is not None
        }
        want = (
            ("half_width", "half_width_pct")
            if d.law == "uniform"
            else ("three_sigma", "three_sigma_pct")
        )
        if len(spreads) != 1 or next(iter(spreads)) not in want:
            raise ScenarioError(
                fname, key, f"a {d.law} law needs exactly one of {' or '.join(want)}"
            )
        ((k, v),) = spreads.items()
        if not v > 0:
            raise ScenarioError(fname, f"{key}.{k}", f"must be > 0, got {v!r}")
    disp = {d.path for d in sc.dispersions}
    for i, c in enumerate(sc.correlations):
        for side in ("a", "b"):
            if getattr(c, side) not in disp:
                raise ScenarioError(
                    fname, f"correlations[{i}].{side}", "must name a dispersed parameter's path"
                )
        if c.a == c.b:
            raise ScenarioError(fname, f"correlations[{i}]", "a and b must differ")
    if sc.correlations:
        import numpy as np

        paths = [d.path for d in sc.dispersions]
        r = np.eye(len(paths))
        for c in sc.correlations:
            i, j = paths.index(c.a), paths.index(c.b)
            r[i, j] = r[j, i] = c.rho
        if np.linalg.eigvalsh(r).min() <= 1e-12:
            raise ScenarioError(
                fname, "correlations", "correlation matrix is not positive definite"
            )


def _validate_aero(a: Aero, key: str, fname: str) -> None:
    nm, na = len(a.mach), len(a.alpha_deg)
    if nm < 2 or not _increasing(a.mach) or a.mach[0] < 0:
        raise ScenarioError(fname, f"{key}.mach", "needs >= 2 non-negative, strictly increasing")
    if na < 2 or not _increasing(a.alpha_deg) or a.alpha_deg[0] != 0 or a.alpha_deg[-1] > 180:
        raise ScenarioError(
            fname, f"{key}.alpha_deg", "needs >= 2 strictly increasing values from 0 to <= 180"
        )
    for t in ("ca", "cn", "cm"):
        tab = getattr(a, t)
        if len(tab) != nm or any(len(r) != na for r in tab):
            raise ScenarioError(
                fname, f"{key}.{t}", f"must be {nm} rows (Mach) of {na} values (alpha)"
            )
    for t in ("cmq", "clp", "cl0"):
        if len(getattr(a, t)) != nm:
            raise ScenarioError(fname, f"{key}.{t}", f"needs {nm} values, one per Mach")
    below_90 = [j for j, al in enumerate(a.alpha_deg) if al < 90]
    if any(row[j] < 0 for row in a.ca for j in below_90):
        raise ScenarioError(fname, f"{key}.ca", "axial force must be >= 0 below 90 deg incidence")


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


__all__ = [
    "Aero",
    "AeroSet",
    "Analysis",
    "Clamp",
    "Environment",
    "Integration",
    "Parachute",
    "Scenario",
    "Separation",
    "Spring",
    "Stage",
    "Thrust",
    "Wind",
    "get_path",
    "load",
    "packaged_scenario_path",
    "replace_path",
    "scalar_paths",
]
