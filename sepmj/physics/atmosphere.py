"""U.S. Standard Atmosphere 1976 (lower 86 km), batched over numpy arrays.

Reference: COESA, *U.S. Standard Atmosphere, 1976*, NOAA-S/T 76-1562 /
NASA-TM-X-74335, U.S. Government Printing Office, Washington D.C., 1976.

The model is the standard's seven-layer definition of the molecular-scale
temperature T_M as a piecewise-linear function of geopotential altitude H,
from H = 0 to H = 84852 m' (geometric Z = 86 km), with pressure from the
hydrostatic equation integrated layer by layer (the barometric formula for
gradient and for isothermal layers) and density from the ideal-gas law.
Geometric altitude Z is converted with H = r0 Z / (r0 + Z). The troposphere
layer is extended down to Z = -5 km as in the standard's tables.

Temperature returned here is the molecular-scale temperature T_M. It equals
the kinetic temperature T below 80 km geometric; between 80 and 86 km the
kinetic temperature is lower by at most 0.08 K (M/M0 = 0.9995788 at 86 km),
and pressure and density are unaffected because the standard defines them
through T_M.

Altitudes outside [ALT_MIN_M, ALT_MAX_M] are clamped to that range: below
-5 km the -5 km values are returned and above 86 km the model holds the
86 km values. That is a convenience for a simulator that operates far below
86 km, not physics. NaN altitudes give NaN in every output.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

__all__ = ["ALT_MAX_M", "ALT_MIN_M", "Atmosphere", "gas_state", "isa_constant", "state_at", "us76"]

ALT_MIN_M = -5000.0
"""Lowest geometric altitude of the model, m; lower inputs are clamped to it."""
ALT_MAX_M = 86000.0
"""Highest geometric altitude of the model, m; higher inputs are clamped to it."""

# Defining constants of the standard.
R_STAR = 8.31432  # J/(mol K), universal gas constant as used by the standard
M0 = 0.0289644  # kg/mol, sea-level mean molecular weight of air
G0 = 9.80665  # m/s^2, standard gravity (geopotential metre definition)
R0 = 6356766.0  # m, effective Earth radius for the geopotential conversion
GAMMA = 1.4  # ratio of specific heats of air
SUTHERLAND_BETA = 1.458e-6  # kg/(s m K^0.5)
SUTHERLAND_S = 110.4  # K, Sutherland's constant
P0 = 101325.0  # Pa, sea-level pressure
T0 = 288.15  # K, sea-level temperature

_R_AIR = R_STAR / M0  # J/(kg K), specific gas constant
_GMR = G0 * M0 / R_STAR  # K/m, hydrostatic constant g0 M0 / R*

# Layer bases: geopotential altitude (m'), molecular-scale temperature (K) and
# lapse rate dT_M/dH (K/m'), from the standard's Table 4.
_H_BASE = np.array([0.0, 11000.0, 20000.0, 32000.0, 47000.0, 51000.0, 71000.0])
_LAPSE = np.array([-6.5e-3, 0.0, 1.0e-3, 2.8e-3, 0.0, -2.8e-3, -2.0e-3])
_H_TOP = 84852.0  # m', top of the seven-layer system


def _layer_bases() -> tuple[np.ndarray, np.ndarray]:
    """Base temperatures and pressures of the seven layers.

    Returns:
        (T_b, P_b): (7,) K and (7,) Pa, by chaining the layers up from sea level.
    """
    t_base = np.empty(7)
    p_base = np.empty(7)
    t_base[0], p_base[0] = T0, P0
    h_next = np.append(_H_BASE[1:], _H_TOP)
    for i in range(6):
        dh = h_next[i] - _H_BASE[i]
        t_top = t_base[i] + _LAPSE[i] * dh
        if _LAPSE[i] == 0.0:
            p_top = p_base[i] * np.exp(-_GMR * dh / t_base[i])
        else:
            p_top = p_base[i] * (t_base[i] / t_top) ** (_GMR / _LAPSE[i])
        t_base[i + 1], p_base[i + 1] = t_top, p_top
    return t_base, p_base


_T_BASE, _P_BASE = _layer_bases()
_ISOTHERMAL = _LAPSE == 0.0
# Per-layer coefficients, folded so that one gather per coefficient suffices:
#   T_M = T_b + L (H - H_b)                          = _T_ICPT + L H
#   gradient layer:   ln P = ln P_b - (g0 M0 / (R* L)) ln(T_M / T_b)
#   isothermal layer: ln P = ln P_b - (g0 M0 / (R* T_b)) (H - H_b)
#   both:             ln P = _LOGP_ICPT - _C_GRAD ln T_M - _C_ISO H
# (_C_GRAD is 0 in isothermal layers and _C_ISO is 0 in gradient layers.)
_T_ICPT = _T_BASE - _LAPSE * _H_BASE
_C_GRAD = np.where(_ISOTHERMAL, 0.0, _GMR / np.where(_ISOTHERMAL, 1.0, _LAPSE))
_C_ISO = np.where(_ISOTHERMAL, _GMR / _T_BASE, 0.0)
_LOGP_ICPT = np.log(_P_BASE) + _C_GRAD * np.log(_T_BASE) + _C_ISO * _H_BASE
_SOUND_COEF = float(np.sqrt(GAMMA * _R_AIR))  # m/(s K^0.5)


@dataclass(frozen=True)
class Atmosphere:
    """Atmospheric state at a batch of altitudes; every field has the input's shape.

    Attributes:
        temperature_k: (...) K, molecular-scale temperature (= kinetic below 80 km).
        pressure_pa: (...) Pa, static pressure.
        density_kg_m3: (...) kg/m^3, air density.
        speed_of_sound_m_s: (...) m/s, sqrt(gamma R* T / M0).
        dynamic_viscosity_pa_s: (...) Pa s, Sutherland's law (beta=1.458e-6, S=110.4 K).
    """

    temperature_k: np.ndarray
    pressure_pa: np.ndarray
    density_kg_m3: np.ndarray
    speed_of_sound_m_s: np.ndarray
    dynamic_viscosity_pa_s: np.ndarray


@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def state_at(z_m: float) -> tuple[float, float, float, float, float]:
    """US76 at one geometric altitude: the kernel every path uses.

    Args:
        z_m: m, geometric altitude; clamped to [ALT_MIN_M, ALT_MAX_M]; NaN gives NaN.

    Returns:
        (T_M K, P Pa, rho kg/m^3, a m/s, mu Pa s).
    """
    if z_m != z_m:
        nan = np.nan
        return nan, nan, nan, nan, nan
    z = min(max(z_m, ALT_MIN_M), ALT_MAX_M)
    h = z / (1.0 + z * (1.0 / R0))  # geopotential altitude H = r0 Z / (r0 + Z), m'
    i = 0
    while i < 6 and h >= _H_BASE[i + 1]:
        i += 1
    t = _LAPSE[i] * h + _T_ICPT[i]  # T_M = T_b + L (H - H_b), K
    p = np.exp(_LOGP_ICPT[i] - (np.log(t) * _C_GRAD[i] + h * _C_ISO[i]))
    rho, a, mu = gas_state(t, p)
    return t, p, rho, a, mu


@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def gas_state(t_k: float, p_pa: float) -> tuple[float, float, float]:
    """Density (kg/m^3), speed of sound (m/s) and viscosity (Pa s) from T and P."""
    rho = p_pa / (t_k * _R_AIR)
    a = np.sqrt(t_k) * _SOUND_COEF
    mu = np.sqrt(t_k) / (t_k + SUTHERLAND_S) * t_k * SUTHERLAND_BETA
    return rho, a, mu


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _us76_fill(z: np.ndarray, block: np.ndarray) -> None:
    for k in range(z.shape[0]):
        t, p, rho, a, mu = state_at(z[k])
        block[0, k], block[1, k], block[2, k], block[3, k], block[4, k] = t, p, rho, a, mu


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _constant_fill(z: np.ndarray, t_k: float, rho: float, block: np.ndarray) -> None:
    p = rho * _R_AIR * t_k
    _, a, mu = gas_state(t_k, p)
    for k in range(z.shape[0]):
        if z[k] != z[k]:
            for r in range(5):
                block[r, k] = np.nan
        else:
            block[0, k], block[1, k], block[2, k], block[3, k], block[4, k] = t_k, p, rho, a, mu


def _result(block: np.ndarray, shape: tuple[int, ...]) -> Atmosphere:
    t, p, rho, a, mu = block
    return Atmosphere(
        temperature_k=t.reshape(shape),
        pressure_pa=p.reshape(shape),
        density_kg_m3=rho.reshape(shape),
        speed_of_sound_m_s=a.reshape(shape),
        dynamic_viscosity_pa_s=mu.reshape(shape),
    )


def us76(alt_m: np.ndarray | float) -> Atmosphere:
    """U.S. Standard Atmosphere 1976 at geometric altitudes.

    Compiled (numba) over the points, with `state_at` as the one kernel: the
    engine's fused force pass calls the same function.

    Args:
        alt_m: (...) m, geometric altitude. Values outside [ALT_MIN_M, ALT_MAX_M]
            are clamped to the range; NaN gives NaN.

    Returns:
        Atmosphere whose fields are float64 arrays of shape (...), views into
        one shared (5, N) block.
    """
    z = np.asarray(alt_m, dtype=np.float64)
    block = np.empty((5, z.size))
    _us76_fill(np.ascontiguousarray(z.reshape(-1)), block)
    return _result(block, z.shape)


def isa_constant(
    alt_m: np.ndarray | float, *, density_kg_m3: float, temperature_k: float
) -> Atmosphere:
    """Altitude-independent atmosphere with the shape of `alt_m`.

    Pressure follows the ideal-gas law P = rho R* T / M0; sound speed and
    viscosity follow from the temperature as in `us76`. Intended for tests
    that need a constant density.

    Args:
        alt_m: (...) m, geometric altitude; only its shape (and NaNs) matter.
        density_kg_m3: kg/m^3, the constant density, > 0.
        temperature_k: K, the constant temperature, > 0.

    Returns:
        Atmosphere whose fields are float64 arrays of shape (...), constant
        except NaN wherever `alt_m` is NaN (as `us76` does).

    Raises:
        ValueError: if density or temperature is not a positive finite number.
    """
    if not (np.isfinite(density_kg_m3) and density_kg_m3 > 0.0):
        raise ValueError(f"density_kg_m3 must be positive and finite, got {density_kg_m3}")
    if not (np.isfinite(temperature_k) and temperature_k > 0.0):
        raise ValueError(f"temperature_k must be positive and finite, got {temperature_k}")
    z = np.asarray(alt_m, dtype=np.float64)
    block = np.empty((5, z.size))
    _constant_fill(
        np.ascontiguousarray(z.reshape(-1)), float(temperature_k), float(density_kg_m3), block
    )
    return _result(block, z.shape)
