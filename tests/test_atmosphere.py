"""Tests for sepmj.physics.atmosphere against the U.S. Standard Atmosphere 1976.

Reference: COESA, *U.S. Standard Atmosphere, 1976*, NOAA-S/T 76-1562 /
NASA-TM-X-74335 (NTRS 19770009539). Table I (temperature, pressure, density)
and Table III (speed of sound, dynamic viscosity), the pages stepped in
GEOMETRIC altitude Z. Pressure is printed there in mb; it is written here in
Pa with the same mantissa (1 mb = 100 Pa exactly).

Provenance of the table values: transcribed from the scanned standard (the
transcription in celikgo/galata, tests/validation/reference/ussa1976.csv,
which records its reading method), and every value re-derived here from the
seven-layer definitions (see the per-row comments; "model" is the value this
module computes). Each one agrees within one unit of its last printed digit.
"""

import dataclasses
from decimal import Decimal

import numpy as np
import pytest

from sepmj.physics.atmosphere import ALT_MAX_M, ALT_MIN_M, Atmosphere, isa_constant, us76

# Tolerances -----------------------------------------------------------------
TABLE_ULP_TOL = 1.0  # units in the table's last printed digit: rounding (0.5) plus the
# table's own arithmetic, which is up to ~1 unit off its defining equations (11 km, 71 km P, rho)
LAYER_BASE_REL_TOL = 1e-6  # layer-base values are quoted to 7 significant figures
CONTINUITY_REL_TOL = 1e-6  # across a layer boundary, +-1 mm of altitude moves P by ~1e-7
ISA_REL_TOL = 1e-12  # isa_constant is closed-form: only floating-point rounding
TOP_REL_TOL = 1e-4  # 86 km values quoted to 5 significant figures
BATCH_REL_TOL = 1e-14  # batched vs one-at-a-time: identical arithmetic up to rounding

FIELDS = (
    "temperature_k",
    "pressure_pa",
    "density_kg_m3",
    "speed_of_sound_m_s",
    "dynamic_viscosity_pa_s",
)

# Published values, geometric altitude. Strings, so that each cell's tolerance
# comes from the digits actually printed.
# (Z m, T K, P Pa, rho kg/m^3, a m/s)
TABLE_I_III = [
    # model: 288.150, 101325 (exact by definition), 1.22500, 340.294
    (0.0, "288.150", "1.01325E+05", "1.2250E+00", "340.29"),
    # H = 4996.1 m'; model: 255.676, 54048.3, 0.736428, 320.546
    (5000.0, "255.676", "5.4048E+04", "7.3643E-01", "320.55"),
    # H = 10981.0 m', still in the troposphere; model: 216.7735, 22699.96, 0.364802,
    # 295.154. The table prints 2.2699E+02 mb (the model rounds to 2.2700; 0.96 unit off).
    (11000.0, "216.774", "2.2699E+04", "3.6480E-01", "295.15"),
    # H = 19937.3 m', isothermal layer; model: 216.650, 5529.31, 0.0889099, 295.070
    (20000.0, "216.650", "5.5293E+03", "8.8910E-02", "295.07"),
    # H = 31839.7 m', +1.0 K/km layer; model: 228.4897, 889.064, 0.0135552, 303.025
    (32000.0, "228.490", "8.8906E+02", "1.3555E-02", "303.02"),
    # H = 46655.0 m', i.e. still in the +2.8 K/km layer (the stratopause 270.65 K,
    # 110.91 Pa is at 47 km GEOPOTENTIAL = 47.350 km geometric); model: 269.6841,
    # 115.851, 1.49652e-3, 329.210
    (47000.0, "269.684", "1.1585E+02", "1.4965E-03", "329.21"),
    # H = 50594.1 m', isothermal 270.65 K layer; model: 270.650, 70.4580, 9.06902e-4, 329.799
    (51000.0, "270.650", "7.0458E+01", "9.0690E-04", "329.80"),
    # H = 70215.7 m', i.e. in the -2.8 K/km layer 51..71 km' (NOT the 214.65 K base of
    # the 71 km' layer): T = 270.65 - 2.8e-3 * (70215.7 - 51000) = 216.846 K;
    # model: 216.8459, 4.47956, 7.19652e-5, 295.203 (table P, rho within 0.63, 0.85 unit)
    (71000.0, "216.846", "4.4795E+00", "7.1966E-05", "295.20"),
]

# Layer bases (geopotential H m', T_M K, P Pa), derived from the layer definitions
# by chaining the barometric formula up from 101325 Pa; these are also the P_b
# values quoted from the standard's Table 4 (there in mb, to 7 significant figures).
LAYER_BASES = [
    (0.0, 288.15, 101325.0),
    (11000.0, 216.65, 22632.06),
    (20000.0, 216.65, 5474.889),
    (32000.0, 228.65, 868.0187),
    (47000.0, 270.65, 110.9063),
    (51000.0, 270.65, 66.93887),
    (71000.0, 214.65, 3.956420),
    (84852.0, 186.946, 0.3733836),
]

R0 = 6356766.0  # m, the standard's Earth radius for geopotential altitude


def _geometric(h_m: float) -> float:
    """Geometric altitude (m) of geopotential altitude h_m (m'): Z = r0 H / (r0 - H)."""
    return R0 * h_m / (R0 - h_m)


def _last_digit(printed: str) -> float:
    """Value of one unit in the last printed digit of a decimal string."""
    return float(Decimal(1).scaleb(Decimal(printed).as_tuple().exponent))


def _assert_table(computed: float, printed: str) -> None:
    """Assert `computed` is within TABLE_ULP_TOL units of the last printed digit."""
    ulp = _last_digit(printed)
    off = abs(computed - float(printed)) / ulp
    assert off <= TABLE_ULP_TOL, f"{computed!r} vs table {printed}: {off:.3f} units off"


# Published table values -------------------------------------------------------


@pytest.mark.parametrize(("alt_m", "t", "p", "rho", "a"), TABLE_I_III)
def test_matches_published_table(alt_m: float, t: str, p: str, rho: str, a: str) -> None:
    atm = us76(alt_m)
    _assert_table(float(atm.temperature_k), t)
    _assert_table(float(atm.pressure_pa), p)
    _assert_table(float(atm.density_kg_m3), rho)
    _assert_table(float(atm.speed_of_sound_m_s), a)


def test_table_batched_matches_table() -> None:
    alts = np.array([row[0] for row in TABLE_I_III])
    atm = us76(alts)
    for k, (_, t, p, rho, a) in enumerate(TABLE_I_III):
        _assert_table(float(atm.temperature_k[k]), t)
        _assert_table(float(atm.pressure_pa[k]), p)
        _assert_table(float(atm.density_kg_m3[k]), rho)
        _assert_table(float(atm.speed_of_sound_m_s[k]), a)


def test_sutherland_viscosity_sea_level() -> None:
    # Table III, 0 km: 1.7894E-05 Pa s; model 1.78938e-5.
    _assert_table(float(us76(0.0).dynamic_viscosity_pa_s), "1.7894E-05")


@pytest.mark.parametrize(("h_m", "t_k", "p_pa"), LAYER_BASES)
def test_layer_bases(h_m: float, t_k: float, p_pa: float) -> None:
    atm = us76(_geometric(h_m))
    np.testing.assert_allclose(atm.temperature_k, t_k, rtol=LAYER_BASE_REL_TOL)
    np.testing.assert_allclose(atm.pressure_pa, p_pa, rtol=LAYER_BASE_REL_TOL)


def test_top_of_model() -> None:
    # 86 km geometric = 84852.05 m'. Table I: P = 3.7338E-03 mb = 0.37338 Pa. The
    # kinetic temperature printed there is 186.87 K; this module returns the
    # molecular-scale temperature, 186.946 K (kinetic * M0 / M, M/M0 = 0.9995788).
    atm = us76(ALT_MAX_M)
    np.testing.assert_allclose(atm.pressure_pa, 0.37338, rtol=TOP_REL_TOL)
    np.testing.assert_allclose(atm.temperature_k, 186.946, rtol=TOP_REL_TOL)


# Geometric vs geopotential altitude ---------------------------------------------


def test_geometric_not_geopotential_at_11km() -> None:
    # 11 km geometric is 10981.0 m' geopotential: still troposphere, so T is
    # 216.65 + 6.5e-3 * (11000 - 10981.0) = 216.774 K, not the tropopause 216.65 K.
    t_11 = float(us76(11000.0).temperature_k)
    h_11 = R0 * 11000.0 / (R0 + 11000.0)
    assert t_11 == pytest.approx(216.65 + 6.5e-3 * (11000.0 - h_11), abs=1e-9)
    assert t_11 - 216.65 > 0.12
    # The tropopause (11 km geopotential) is at 11019.07 m geometric.
    z_trop = _geometric(11000.0)
    assert z_trop == pytest.approx(11019.07, abs=0.01)
    np.testing.assert_allclose(us76(z_trop).temperature_k, 216.65, rtol=1e-12)
    assert float(us76(z_trop - 10.0).temperature_k) > 216.65


# Shapes, dtypes, clamping, NaN --------------------------------------------------


@pytest.mark.parametrize("shape", [(), (1,), (7,), (4, 3), (2, 3, 4), (0,), (0, 3)])
def test_shapes_preserved(shape: tuple[int, ...]) -> None:
    rng = np.random.default_rng(0)
    alt = rng.uniform(ALT_MIN_M, ALT_MAX_M, size=shape)
    atm = us76(alt)
    for name in FIELDS:
        value = getattr(atm, name)
        assert isinstance(value, np.ndarray), name
        assert value.shape == shape, name
        assert value.dtype == np.float64, name


def test_python_scalar_int_and_list_inputs() -> None:
    assert us76(1000).pressure_pa.shape == ()
    assert us76(1000).pressure_pa.dtype == np.float64
    assert us76([0.0, 1000.0, 2000.0]).pressure_pa.shape == (3,)
    assert us76(np.float32(1000.0)).pressure_pa.dtype == np.float64


def test_batched_equals_elementwise_and_input_untouched() -> None:
    rng = np.random.default_rng(1)
    alt = rng.uniform(-6000.0, 90000.0, size=(50, 3))
    alt_copy = alt.copy()
    atm = us76(alt)
    np.testing.assert_array_equal(alt, alt_copy)
    for idx in [(0, 0), (7, 1), (49, 2)]:
        one = us76(float(alt[idx]))
        for name in FIELDS:
            np.testing.assert_allclose(
                getattr(atm, name)[idx], getattr(one, name), rtol=BATCH_REL_TOL
            )


def test_non_contiguous_input() -> None:
    alt = np.linspace(0.0, 30000.0, 40).reshape(4, 10)[:, ::3]
    atm = us76(alt)
    ref = us76(np.ascontiguousarray(alt))
    for name in FIELDS:
        np.testing.assert_array_equal(getattr(atm, name), getattr(ref, name))


def test_clamped_outside_range() -> None:
    low, high = us76(ALT_MIN_M), us76(ALT_MAX_M)
    atm = us76(np.array([-1.0e4, -np.inf, 1.0e5, 1.0e7, np.inf]))
    for name in FIELDS:
        value = getattr(atm, name)
        np.testing.assert_array_equal(value[:2], getattr(low, name))
        np.testing.assert_array_equal(value[2:], getattr(high, name))
    assert ALT_MIN_M == -5000.0
    assert ALT_MAX_M == 86000.0


def test_nan_gives_nan() -> None:
    atm = us76(np.array([0.0, np.nan, 30000.0]))
    for name in FIELDS:
        value = getattr(atm, name)
        assert np.isnan(value[1]), name
        assert np.all(np.isfinite(value[[0, 2]])), name
    assert np.isnan(us76(float("nan")).pressure_pa)


# Physical behaviour ----------------------------------------------------------------


def test_pressure_and_density_strictly_decreasing() -> None:
    alt = np.arange(ALT_MIN_M, ALT_MAX_M + 1.0, 10.0)
    atm = us76(alt)
    assert np.all(np.diff(atm.pressure_pa) < 0.0)
    assert np.all(np.diff(atm.density_kg_m3) < 0.0)


@pytest.mark.parametrize("h_m", [11000.0, 20000.0, 32000.0, 47000.0, 51000.0, 71000.0])
def test_continuous_across_layer_boundaries(h_m: float) -> None:
    z = _geometric(h_m)
    below, above = us76(z - 1e-3), us76(z + 1e-3)
    for name in FIELDS:
        np.testing.assert_allclose(
            getattr(below, name), getattr(above, name), rtol=CONTINUITY_REL_TOL
        )


def test_ideal_gas_and_sound_speed_consistency() -> None:
    alt = np.linspace(ALT_MIN_M, ALT_MAX_M, 1001)
    atm = us76(alt)
    r_air = 8.31432 / 0.0289644
    np.testing.assert_allclose(
        atm.pressure_pa, atm.density_kg_m3 * r_air * atm.temperature_k, rtol=1e-13
    )
    np.testing.assert_allclose(
        atm.speed_of_sound_m_s, np.sqrt(1.4 * r_air * atm.temperature_k), rtol=1e-13
    )
    t = atm.temperature_k
    np.testing.assert_allclose(
        atm.dynamic_viscosity_pa_s, 1.458e-6 * t**1.5 / (t + 110.4), rtol=1e-13
    )


def test_atmosphere_is_frozen() -> None:
    atm = us76(0.0)
    assert isinstance(atm, Atmosphere)
    with pytest.raises(dataclasses.FrozenInstanceError):
        atm.pressure_pa = np.array(0.0)  # type: ignore[misc]


# isa_constant ------------------------------------------------------------------------


@pytest.mark.parametrize("shape", [(), (5,), (4, 3)])
def test_isa_constant_shapes_and_values(shape: tuple[int, ...]) -> None:
    alt = np.linspace(0.0, 40000.0, int(np.prod(shape))).reshape(shape)
    atm = isa_constant(alt, density_kg_m3=1.225, temperature_k=288.15)
    sea = us76(0.0)
    for name in FIELDS:
        value = getattr(atm, name)
        assert isinstance(value, np.ndarray), name
        assert value.shape == shape, name
        assert value.dtype == np.float64, name
    np.testing.assert_allclose(atm.density_kg_m3, np.full(shape, 1.225), rtol=ISA_REL_TOL)
    np.testing.assert_array_equal(atm.temperature_k, np.full(shape, 288.15))
    # Ideal gas: 1.225 * (8.31432 / 0.0289644) * 288.15 = 101325.03 Pa.
    np.testing.assert_allclose(
        atm.pressure_pa, 1.225 * 8.31432 / 0.0289644 * 288.15, rtol=ISA_REL_TOL
    )
    for name in ("speed_of_sound_m_s", "dynamic_viscosity_pa_s"):
        np.testing.assert_allclose(getattr(atm, name), getattr(sea, name), rtol=ISA_REL_TOL)


def test_isa_constant_nan_and_validation() -> None:
    atm = isa_constant(np.array([0.0, np.nan]), density_kg_m3=0.5, temperature_k=250.0)
    assert np.isnan(atm.density_kg_m3[1])
    assert atm.density_kg_m3[0] == pytest.approx(0.5, rel=ISA_REL_TOL)
    for bad in (
        {"density_kg_m3": 0.0, "temperature_k": 250.0},
        {"density_kg_m3": 1.0, "temperature_k": -1.0},
        {"density_kg_m3": float("nan"), "temperature_k": 250.0},
    ):
        with pytest.raises(ValueError):
            isa_constant(0.0, **bad)
