"""NASA's NESC atmospheric check cases: the cases, the published data, and the comparison.

The cases and data are those of E. B. Jackson et al., *Check-Cases for Verification of
6-Degree-of-Freedom Flight Vehicle Simulations*, NASA/TM-2015-218675 (cases 1, 2, 3, 6
and 9); `../shared/nesc/README.md` describes the files. This module

- states each case's vehicle and initial state in SI (`CASES`);
- reads every `Atmos_NN_sim_KK.csv` of a case, in SI, on one 10 Hz grid (`reference`);
- takes the median of the simulations and their spread per variable and time;
- compares a trajectory of ours with the median against issue #19's tolerances
  (`compare`) and draws ours over theirs (`figure`).

Variable keys are those of `sepmj.physics.wgs84.nesc_outputs`. A tool, not part of the
package: `tools/nesc.py` and the tests import it by path.
"""

from __future__ import annotations

import csv
import gzip
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from sepmj.physics import wgs84

FT_M = 0.3048
"""m per ft, exact."""
SLUG_KG = 0.45359237 * 9.80665 / FT_M
"""kg per slug, exact from the pound and standard gravity (14.5939029; the README's 14.5939)."""
SLUG_FT2_KG_M2 = SLUG_KG * FT_M**2
"""kg m^2 per slug ft^2."""

SHARED_DIR = Path(__file__).resolve().parents[1].parent / "shared" / "nesc"
VENDORED_DIR = Path(__file__).resolve().parents[1] / "tests" / "data" / "nesc"
DATA_DIR = SHARED_DIR if SHARED_DIR.is_dir() else VENDORED_DIR
"""The data's default place: ../shared/nesc from the repository root, else the
copy in tests/data/nesc (its rows on the 0.1 s grid, gzipped; its README.md)."""

GRID_S = np.round(np.arange(301) * 0.1, 10)
"""(301,) s, the common output grid: every 0.1 s from 0 to 30 s."""

KEYS = (
    "lat_deg",
    "lon_deg",
    "alt_m",
    "v_north_m_s",
    "v_east_m_s",
    "v_down_m_s",
    "yaw_deg",
    "pitch_deg",
    "roll_deg",
    "p_deg_s",
    "q_deg_s",
    "r_deg_s",
    "local_gravity_m_s2",
)
"""The variables read from the data, as `wgs84.nesc_outputs` names them."""

EULER_KEYS = ("yaw_deg", "pitch_deg", "roll_deg")
WRAPPED_KEYS = ("yaw_deg", "roll_deg")
"""Angles that wrap at +-180 deg (pitch stays within +-90)."""
EULER_SIMS = ("01", "04", "05", "06")
"""The sims whose Euler angles make the median: issue #19, sim 02 differs by degrees in
case 2 and sim 03 has no attitude."""

# NESC column -> (key, factor to SI). The first column of a name counts (sim 05 repeats
# feVelocity_ft_s_Z at the end).
_COLUMNS = {
    "latitude_deg": ("lat_deg", 1.0),
    "longitude_deg": ("lon_deg", 1.0),
    "altitudeMsl_ft": ("alt_m", FT_M),
    "feVelocity_ft_s_X": ("v_north_m_s", FT_M),
    "feVelocity_ft_s_Y": ("v_east_m_s", FT_M),
    "feVelocity_ft_s_Z": ("v_down_m_s", FT_M),
    "eulerAngle_deg_Yaw": ("yaw_deg", 1.0),
    "eulerAngle_deg_Pitch": ("pitch_deg", 1.0),
    "eulerAngle_deg_Roll": ("roll_deg", 1.0),
    "bodyAngularRateWrtEi_deg_s_Roll": ("p_deg_s", 1.0),
    "bodyAngularRateWrtEi_deg_s_Pitch": ("q_deg_s", 1.0),
    "bodyAngularRateWrtEi_deg_s_Yaw": ("r_deg_s", 1.0),
    "localGravity_ft_s2": ("local_gravity_m_s2", FT_M),
}
_GRID_MATCH_S = 1e-4  # a sample counts as a grid point's within this (sim 05's float32 times)


@dataclass(frozen=True)
class Tolerance:
    """Issue #19's acceptance tolerances against the NASA median, at every output time."""

    alt_m: float
    horizontal_m: float
    v_ned_m_s: float
    rate_deg_s: float = 0.01
    euler_deg: float = 0.5


@dataclass(frozen=True)
class Vehicle:
    """A case's rigid body and its constant aerodynamic coefficients (SI).

    Drag is D = qbar S C_D along the air-relative velocity. Damping moments are
    L = qbar S b C_lp (p b / 2V), M = qbar S c C_mq (q c / 2V), N = qbar S b C_nr (r b / 2V),
    with V the airspeed and qbar = rho V^2 / 2 (the report's non-dimensional rates).
    Inertia is about principal body axes (Ixx, Iyy, Izz; the cases have no products).

    Which rates damp: case 3's sims 01 and 04 damp the rates relative to inertial
    (theirs decay to 1e-23 deg/s), sim 06 those relative to the Earth (its decay to
    the Earth's 0.0042 deg/s). tests/test_wgs84.py damps the inertial rates and
    meets the median within 0.002 deg/s; the Earth-relative ones give 0.004.
    """

    mass_kg: float
    inertia_kg_m2: tuple[float, float, float]
    s_ref_m2: float = 0.0
    b_ref_m: float = 0.0
    c_ref_m: float = 0.0
    cd: float = 0.0
    clp: float = 0.0
    cmq: float = 0.0
    cnr: float = 0.0


@dataclass(frozen=True)
class Case:
    """One check case: its data folder, vehicle, initial state and tolerances.

    The initial state is the `wgs84.initial_state` arguments: geodetic position,
    Earth-relative NED velocity, 3-2-1 attitude relative to NED, and body rates with
    `omega_wrt` saying relative to what.
    """

    number: int
    folder: str
    title: str
    vehicle: Vehicle
    air: bool
    lat_deg: float
    lon_deg: float
    alt_m: float
    v_ned_m_s: tuple[float, float, float]
    euler_deg: tuple[float, float, float]
    omega_body_rad_s: tuple[float, float, float]
    omega_wrt: str
    tolerance: Tolerance

    def initial_state(self) -> dict[str, np.ndarray]:
        """The ECI state at t = 0 (`wgs84.initial_state`)."""
        return wgs84.initial_state(
            self.lat_deg,
            self.lon_deg,
            self.alt_m,
            np.array(self.v_ned_m_s),
            np.array(self.euler_deg),
            np.array(self.omega_body_rad_s),
            self.omega_wrt,
        )


_SPHERE = Vehicle(
    mass_kg=1.0 * SLUG_KG,
    inertia_kg_m2=(3.6 * SLUG_FT2_KG_M2,) * 3,
    s_ref_m2=0.1963495 * FT_M**2,
    cd=0.1,
)
_BRICK = Vehicle(
    mass_kg=0.155404754 * SLUG_KG,
    inertia_kg_m2=tuple(i * SLUG_FT2_KG_M2 for i in (0.00189422, 0.006211019, 0.007194665)),
)
_DAMPED_BRICK = Vehicle(
    mass_kg=_BRICK.mass_kg,
    inertia_kg_m2=_BRICK.inertia_kg_m2,
    s_ref_m2=0.22222 * FT_M**2,
    b_ref_m=FT_M / 3.0,
    c_ref_m=2.0 * FT_M / 3.0,
    clp=-1.0,
    cmq=-1.0,
    cnr=-1.0,
)
_DROP = {"lat_deg": 0.0, "lon_deg": 0.0, "alt_m": 30000.0 * FT_M, "v_ned_m_s": (0.0, 0.0, 0.0)}
_LEVEL = (0.0, 0.0, 0.0)
_TUMBLE_RAD_S = tuple(float(np.radians(w)) for w in (10.0, 20.0, 30.0))

CASES = {
    1: Case(
        1, "Atmos_01_DroppedSphere", "dropped sphere, no drag",
        Vehicle(_SPHERE.mass_kg, _SPHERE.inertia_kg_m2), False,
        **_DROP, euler_deg=_LEVEL, omega_body_rad_s=_LEVEL, omega_wrt="inertial",
        tolerance=Tolerance(alt_m=0.3, horizontal_m=0.3, v_ned_m_s=0.03),
    ),
    2: Case(
        2, "Atmos_02_TumblingBrickNoDamping", "tumbling brick, no damping", _BRICK, False,
        **_DROP, euler_deg=_LEVEL, omega_body_rad_s=_TUMBLE_RAD_S, omega_wrt="inertial",
        tolerance=Tolerance(alt_m=0.3, horizontal_m=0.3, v_ned_m_s=0.03),
    ),
    3: Case(
        3, "Atmos_03_TumblingBrickDamping", "tumbling brick with damping", _DAMPED_BRICK, True,
        **_DROP, euler_deg=_LEVEL, omega_body_rad_s=_TUMBLE_RAD_S, omega_wrt="inertial",
        tolerance=Tolerance(alt_m=0.3, horizontal_m=0.3, v_ned_m_s=0.03),
    ),
    6: Case(
        6, "Atmos_06_DroppedSphereEllipsoidalNoWind", "dropped sphere with drag", _SPHERE, True,
        **_DROP, euler_deg=_LEVEL, omega_body_rad_s=_LEVEL, omega_wrt="inertial",
        tolerance=Tolerance(alt_m=0.3, horizontal_m=0.3, v_ned_m_s=0.1),
    ),
    9: Case(
        9, "Atmos_09_EastwardCannonball", "eastward cannonball", _SPHERE, True,
        lat_deg=0.0, lon_deg=0.0, alt_m=0.0, v_ned_m_s=(0.0, 1000.0 * FT_M, -1000.0 * FT_M),
        euler_deg=(90.0, 0.0, 0.0), omega_body_rad_s=_LEVEL, omega_wrt="earth",
        tolerance=Tolerance(alt_m=1.5, horizontal_m=2.0, v_ned_m_s=0.15),
    ),
}  # fmt: skip
"""The five cases here, by NESC number."""


def wrap_deg(x: np.ndarray | float) -> np.ndarray:
    """Angles wrapped to [-180, 180) deg, same shape; those already there unchanged
    (bit for bit: a small difference keeps its relative precision)."""
    x = np.asarray(x, dtype=float)
    return np.where((x >= -180.0) & (x < 180.0), x, (x + 180.0) % 360.0 - 180.0)


def read_sim(path: Path) -> dict[str, np.ndarray]:
    """One simulation's CSV in SI: t_s and whichever of KEYS it has, each (n,).

    Args:
        path: an Atmos_NN_sim_KK.csv (or .csv.gz).

    Returns:
        dict with "t_s" (n,) s and one (n,) array per variable the file has.
    """
    opener = gzip.open if path.suffix == ".gz" else open
    with opener(path, "rt", newline="") as fh:
        header = next(csv.reader(fh))
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    out = {"t_s": data[:, header.index("time")]}
    for col, (key, factor) in _COLUMNS.items():
        if col in header:
            out[key] = data[:, header.index(col)] * factor
    return out


def on_grid(sim: dict[str, np.ndarray], grid_s: np.ndarray = GRID_S) -> dict[str, np.ndarray]:
    """A simulation's samples at the grid times (the sample within 1e-4 s of each).

    Sims write at 10 Hz (sim 05 at 100 Hz, in float32 times): every grid time has a
    sample, so nothing is interpolated.

    Raises:
        ValueError: if a grid time has no sample.
    """
    t = sim["t_s"]
    k = np.clip(np.searchsorted(t, grid_s), 1, len(t) - 1)
    k = np.where(np.abs(t[k - 1] - grid_s) < np.abs(t[k] - grid_s), k - 1, k)
    if np.any(np.abs(t[k] - grid_s) > _GRID_MATCH_S):
        raise ValueError("a grid time has no sample within 1e-4 s")
    return {key: v[k] for key, v in sim.items() if key != "t_s"}


def _members(sims: dict[str, dict[str, np.ndarray]], key: str) -> list[str]:
    ids = [s for s in sorted(sims) if key in sims[s]]
    return [s for s in ids if s in EULER_SIMS] if key in EULER_KEYS else ids


def _stack(sims: dict[str, dict[str, np.ndarray]], key: str) -> np.ndarray:
    v = np.stack([sims[s][key] for s in _members(sims, key)])
    if key in WRAPPED_KEYS:
        v = v[0] + wrap_deg(v - v[0])
    return v


@dataclass(frozen=True)
class Reference:
    """A case's NASA data on GRID_S.

    Attributes:
        t_s: (T,) s.
        sims: sim id ("01" ...) -> key -> (T,); a sim lacks the keys its file lacks.
        median: key -> (T,), the median of the sims that have the key (Euler angles:
            EULER_SIMS only; yaw and roll taken about the first member's value, then
            wrapped).
        spread: key -> (T,), max - min over the same sims (angles likewise unwrapped).
    """

    t_s: np.ndarray
    sims: dict[str, dict[str, np.ndarray]]
    median: dict[str, np.ndarray]
    spread: dict[str, np.ndarray]

    def members(self, key: str) -> list[str]:
        """The sims that make the median and spread of one variable."""
        return _members(self.sims, key)

    def stack(self, key: str) -> np.ndarray:
        """(S, T): the member sims of one variable; wrapped angles unwrapped about the
        first member, so that the values differ by less than 180 deg."""
        return _stack(self.sims, key)


def reference(case: int, data_dir: Path = DATA_DIR) -> Reference:
    """Every simulation of a case, on GRID_S, with their median and spread.

    Args:
        case: the NESC case number (a key of CASES).
        data_dir: the folder holding the Atmos_NN_* folders.

    Raises:
        FileNotFoundError: if the case's folder has no Atmos_NN_sim_KK.csv.
    """
    folder = Path(data_dir) / CASES[case].folder
    paths = sorted(folder.glob(f"Atmos_{case:02d}_sim_*.csv")) or sorted(
        folder.glob(f"Atmos_{case:02d}_sim_*.csv.gz")
    )
    if not paths:
        raise FileNotFoundError(f"no Atmos_{case:02d}_sim_*.csv in {folder}")
    sims = {p.name.split(".")[0].rsplit("_", 1)[-1]: on_grid(read_sim(p)) for p in paths}
    median, spread = {}, {}
    for key in KEYS:
        if _members(sims, key):
            v = _stack(sims, key)
            med = np.median(v, axis=0)
            median[key] = wrap_deg(med) if key in WRAPPED_KEYS else med
            spread[key] = np.ptp(v, axis=0)
    return Reference(t_s=GRID_S.copy(), sims=sims, median=median, spread=spread)


def north_east_m(
    lat_deg: np.ndarray, lon_deg: np.ndarray, lat0_deg: np.ndarray, lon0_deg: np.ndarray, alt_m
) -> tuple[np.ndarray, np.ndarray]:
    """Horizontal offset of (lat, lon) from (lat0, lon0), m, on the WGS-84 ellipsoid.

    north = d(lat) (M + h), east = d(lon) (N + h) cos(lat0), with M and N the radii of
    curvature at lat0 and the angles in radians (exact to first order in the offset;
    the offsets here are metres on a 6,400 km radius).

    Args:
        lat_deg, lon_deg: (...) deg, the point.
        lat0_deg, lon0_deg: (...) deg, the reference point.
        alt_m: (...) m, geodetic height.

    Returns:
        (north_m, east_m), (...) each.
    """
    m, n = wgs84.radii_of_curvature(lat0_deg)
    north = np.radians(np.asarray(lat_deg) - lat0_deg) * (m + alt_m)
    east = np.radians(wrap_deg(np.asarray(lon_deg) - lon0_deg)) * (n + alt_m)
    return north, east * np.cos(np.radians(lat0_deg))


def resample(ours: dict[str, np.ndarray], t_s: np.ndarray, grid_s: np.ndarray) -> dict:
    """Our trajectory at the grid times (linear; wrapped angles unwrapped first).

    Args:
        ours: key -> (n,), at the times t_s.
        t_s: (n,) s, increasing.
        grid_s: (T,) s, within [t_s[0], t_s[-1]].

    Returns:
        key -> (T,); exact wherever a grid time is one of t_s.
    """
    out = {}
    for key, v in ours.items():
        v = np.asarray(v, dtype=float)
        if key in WRAPPED_KEYS:
            out[key] = wrap_deg(np.interp(grid_s, t_s, np.unwrap(v, period=360.0)))
        else:
            out[key] = np.interp(grid_s, t_s, v)
    return out


@dataclass(frozen=True)
class Row:
    """One line of the verification table.

    Attributes:
        case: NESC case number.
        variable: a KEY, or north_m / east_m / horizontal_m for the position.
        max_dev: largest |ours - median| over the compared times, in the variable's unit
            (angles wrapped; the position rows in m).
        nasa_spread: largest max - min over the NASA sims, same unit (horizontal_m: the
            largest distance between two sims).
        tolerance: issue #19's bound on max_dev.
        passed: max_dev <= tolerance.
    """

    case: int
    variable: str
    max_dev: float
    nasa_spread: float
    tolerance: float
    passed: bool

    def as_dict(self) -> dict:
        """The row as a JSON-ready dict."""
        return asdict(self)


def _position_rows(case: int, ref: Reference, ours: dict, k: np.ndarray, tol: float) -> list:
    """The north, east and horizontal rows: ours and each sim against the median."""
    med = ref.median
    lat0, lon0, h = med["lat_deg"][k], med["lon_deg"][k], med["alt_m"][k]
    n, e = north_east_m(ours["lat_deg"], ours["lon_deg"], lat0, lon0, h)
    sims = [
        north_east_m(ref.sims[s]["lat_deg"][k], ref.sims[s]["lon_deg"][k], lat0, lon0, h)
        for s in ref.members("lat_deg")
    ]
    sn, se = np.array([s[0] for s in sims]), np.array([s[1] for s in sims])
    pair = np.hypot(sn[:, None] - sn[None], se[:, None] - se[None])  # (S, S, T)
    devs = {
        "north_m": (np.abs(n), np.ptp(sn, axis=0)),
        "east_m": (np.abs(e), np.ptp(se, axis=0)),
        "horizontal_m": (np.hypot(n, e), pair.max(axis=(0, 1))),
    }
    return [
        Row(case, key, float(d.max()), float(s.max()), tol, bool(d.max() <= tol))
        for key, (d, s) in devs.items()
    ]


def _tolerance_of(tol: Tolerance, key: str) -> float:
    if key == "alt_m":
        return tol.alt_m
    if key.startswith("v_"):
        return tol.v_ned_m_s
    if key in EULER_KEYS:
        return tol.euler_deg
    return tol.rate_deg_s


COMPARED = (
    "alt_m",
    "v_north_m_s",
    "v_east_m_s",
    "v_down_m_s",
    "yaw_deg",
    "pitch_deg",
    "roll_deg",
    "p_deg_s",
    "q_deg_s",
    "r_deg_s",
)
"""The variables compared one by one (latitude and longitude go in as the position rows)."""


def deviation(ref: Reference, key: str, values: np.ndarray, k: np.ndarray) -> np.ndarray:
    """values - the NASA median at grid indices k, signed: wrapped for yaw and roll,
    and in metres (north, east) for lat_deg and lon_deg.

    Args:
        ref: the case's Reference.
        key: a variable of ref.median.
        values: (len(k),), the variable at ref.t_s[k].
        k: (T',) int, grid indices.
    """
    med = ref.median
    lat0, lon0, h = med["lat_deg"][k], med["lon_deg"][k], med["alt_m"][k]
    if key == "lat_deg":
        return north_east_m(values, lon0, lat0, lon0, h)[0]
    if key == "lon_deg":
        return north_east_m(lat0, values, lat0, lon0, h)[1]
    d = np.asarray(values, dtype=float) - med[key][k]
    return wrap_deg(d) if key in WRAPPED_KEYS else d


def compare(
    case: int,
    ours: dict[str, np.ndarray],
    t_s: np.ndarray,
    ref: Reference | None = None,
    data_dir: Path = DATA_DIR,
) -> list[Row]:
    """Our trajectory against the NASA median of a case, per variable.

    Every grid time within our run (t_s[0] .. t_s[-1], so a shortened run is compared
    over its length) counts; ours is interpolated onto the grid where its times differ.

    Args:
        case: NESC case number.
        ours: `wgs84.nesc_outputs` keys -> (n,); lat_deg, lon_deg and alt_m at least.
            Variables left out are not compared.
        t_s: (n,) s, increasing, the times of ours.
        ref: the case's Reference, read from data_dir if not given.
        data_dir: the data's folder.

    Returns:
        Rows: the position (north_m, east_m, horizontal_m) and then COMPARED, in that
        order, for the variables both sides have.
    """
    ref = reference(case, data_dir) if ref is None else ref
    t_s = np.asarray(t_s, dtype=float)
    k = np.flatnonzero((ref.t_s >= t_s[0] - 1e-9) & (ref.t_s <= t_s[-1] + 1e-9))
    mine = resample(ours, t_s, ref.t_s[k])
    tol = CASES[case].tolerance
    rows = _position_rows(case, ref, mine, k, tol.horizontal_m)
    for key in COMPARED:
        if key not in mine or key not in ref.median:
            continue
        d = np.abs(deviation(ref, key, mine[key], k))
        lim = _tolerance_of(tol, key)
        spread = float(ref.spread[key][k].max())
        rows.append(Row(case, key, float(d.max()), spread, lim, bool(d.max() <= lim)))
    return rows


_PANELS = (
    ("alt_m", "altitude, m", "m"),
    ("lat_deg", "latitude, deg", "north, m"),
    ("lon_deg", "longitude, deg", "east, m"),
    ("v_north_m_s", "v north, m/s", "m/s"),
    ("v_east_m_s", "v east, m/s", "m/s"),
    ("v_down_m_s", "v down, m/s", "m/s"),
    ("yaw_deg", "yaw, deg", "deg"),
    ("pitch_deg", "pitch, deg", "deg"),
    ("roll_deg", "roll, deg", "deg"),
    ("p_deg_s", "p, deg/s", "deg/s"),
    ("q_deg_s", "q, deg/s", "deg/s"),
    ("r_deg_s", "r, deg/s", "deg/s"),
)


def figure(
    case: int,
    ours: dict[str, np.ndarray],
    t_s: np.ndarray,
    path: Path,
    ref: Reference | None = None,
    label: str = "sepmj",
    data_dir: Path = DATA_DIR,
) -> Path:
    """Ours over theirs: per variable, a panel of the values (every NASA sim thin, ours
    dashed) and under it one of the deviations from the NASA median, with the
    tolerance in its title (and its lines, where they fall inside the view).

    Args:
        case: NESC case number.
        ours: `wgs84.nesc_outputs` keys -> (n,) at t_s.
        t_s: (n,) s, increasing.
        path: the PNG to write (e.g. docs/nesc_case_01.png).
        ref: the case's Reference, read from data_dir if not given.
        label: our line's legend entry.
        data_dir: the data's folder.

    Returns:
        path.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ref = reference(case, data_dir) if ref is None else ref
    t_s = np.asarray(t_s, dtype=float)
    k = np.flatnonzero((ref.t_s >= t_s[0] - 1e-9) & (ref.t_s <= t_s[-1] + 1e-9))
    mine = resample(ours, t_s, ref.t_s[k])
    tol = CASES[case].tolerance
    fig, axes = plt.subplots(8, 3, figsize=(13, 20), sharex=True)
    for n, (key, title, dev_unit) in enumerate(_PANELS):
        top, bottom = axes[2 * (n // 3), n % 3], axes[2 * (n // 3) + 1, n % 3]
        lim = tol.horizontal_m if key in ("lat_deg", "lon_deg") else _tolerance_of(tol, key)
        seen = [0.0]
        for s in sorted(ref.sims):
            if key in ref.sims[s]:
                top.plot(ref.t_s, ref.sims[s][key], lw=0.8, alpha=0.6, label=f"NASA sim {s}")
                d = deviation(ref, key, ref.sims[s][key][k], k)
                bottom.plot(ref.t_s[k], d, lw=0.8, alpha=0.6)
                if s in ref.members(key):
                    seen.append(np.abs(d).max())
        if key in mine:
            top.plot(t_s, ours[key], "k--", lw=1.4, label=label)
            d = deviation(ref, key, mine[key], k)
            bottom.plot(ref.t_s[k], d, "k--", lw=1.4)
            seen.append(np.abs(d).max())
        span = 1.2 * max(max(seen), 1e-12)
        bottom.axhline(lim, color="r", ls=":", lw=1.0)
        bottom.axhline(-lim, color="r", ls=":", lw=1.0)
        bottom.set_ylim(-span, span)
        top.set_title(title, fontsize=10)
        bottom.set_title(f"minus the median, {dev_unit} (tolerance {lim:g})", fontsize=9)
        for ax in (top, bottom):
            ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("t, s")
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(f"NESC check case {case}: {CASES[case].title}")
    fig.tight_layout(rect=(0.0, 0.0, 1.0, 0.985))
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return path
