"""The force pass's data layout: the named columns of its per-world parameters
(`PARAM_COLUMNS`, packed by `pack_params`) and diagnostics (`OUT_COLUMNS`), the
ids it indexes (`IDX_NAMES`), and the environment it reads (`Environment`).
`sepmj.sim.stepforces` holds the compiled pass itself.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

PARAM_COLUMNS = (
    "mass_booster_kg",
    "mass_payload_struct_kg",
    "mass_chute_kg",
    "area_booster_m2",
    "length_booster_m",
    "ca_scale_booster",
    "ca_factor_clamped_booster",
    "area_payload_m2",
    "length_payload_m",
    "ca_scale_payload",
    "thrust_level_n",
    "thrust_tail_off_start_s",
    "thrust_tail_off_tau_s",
    "thrust_cutoff_s",
    "bag_cd_s_m2",
    "reefed_cd_s_m2",
    "full_cd_s_m2",
    "reefed_fill_time_s",
    "full_fill_time_s",
    "fill_exponent",
    "cd_s_scale",
    "disreef_time_s",
    "riser_damping_n_s_m",
    "riser_stiffness_n_m",
    "riser_length_m",
    "wake_beta",
    "wake_virtual_origin_diameters",
    "wake_min_q_ratio",
)
OUT_COLUMNS = (
    "vel_booster_x",
    "vel_booster_y",
    "vel_booster_z",
    "vel_payload_x",
    "vel_payload_y",
    "vel_payload_z",
    "vel_chute_x",
    "vel_chute_y",
    "vel_chute_z",
    "mach_booster",
    "mach_payload",
    "q_booster_pa",
    "q_payload_pa",
    "alpha_booster_rad",
    "alpha_payload_rad",
    "axial_booster_n",
    "axial_payload_n",
    "thrust_n",
    "chute_drag_n",
    "chute_cd_s_m2",
    "phase",
    "riser_damping_force_n",
    "wake_q_ratio_booster",
    "wake_q_ratio_chute",
    "alt_booster_m",
    "alt_payload_m",
    "alt_chute_m",
    "mach_chute",
    "q_chute_pa",
    "rate_booster_p",
    "rate_booster_q",
    "rate_booster_r",
    "rate_payload_p",
    "rate_payload_q",
    "rate_payload_r",
    "vel_payload_origin_x",
    "vel_payload_origin_y",
    "vel_payload_origin_z",
)
PARAM = {name: i for i, name in enumerate(PARAM_COLUMNS)}
OUT = {name: i for i, name in enumerate(OUT_COLUMNS)}

# Index layout of the int array `idx` the kernel takes.
IDX_NAMES = (
    "body_booster",
    "body_payload",
    "body_chute",
    "dof_booster",
    "dof_payload",
    "dof_chute",
    "site_booster_aero_ref",
    "site_payload_aero_ref",
    "site_booster_nozzle",
    "site_payload_riser_attach",
    "site_chute_apex",
    "tendon_riser",
    "site_payload_chute_stowage",
)
# Switches of the environment, the int array `env`.
ENV_NAMES = ("atmosphere", "us76", "wind", "gravity", "earth_rotation")
# Switches of the wake, the int array `Environment.wake`: the wake on at all,
# then each effect.
WAKE_NAMES = ("enabled", "booster_behind_payload", "booster_behind_chute", "chute_behind_payload")


def _wake_off() -> np.ndarray:
    return np.zeros(len(WAKE_NAMES), dtype=np.int64)


def _flat_spread() -> np.ndarray:
    return np.array([[0.0, 5.0], [1.0, 1.0]])


@dataclass(frozen=True)
class Environment:
    """What of the environment the force pass needs.

    Attributes:
        switches: (5,) int64, ENV_NAMES on (1) or off (0).
        const_t_k, const_rho_kg_m3: the constant atmosphere's T and rho (used
            when switch "us76" is 0).
        omega_rad_s: (3,) Earth's rotation in the launch frame.
        wind_tab: (3, K) the wind profile as `wind.wind_table` gives it.
        wake: (4,) int64, WAKE_NAMES on (1) or off (0); an effect acts only
            with "enabled" on too.
        wake_tab: (2, K) the wake's Mach grid and half-width factor.
    """

    switches: np.ndarray
    const_t_k: float
    const_rho_kg_m3: float
    omega_rad_s: np.ndarray
    wind_tab: np.ndarray
    wake: np.ndarray = field(default_factory=_wake_off)
    wake_tab: np.ndarray = field(default_factory=_flat_spread)


def pack_params(columns: dict[str, np.ndarray], n: int) -> np.ndarray:
    """The (N, len(PARAM_COLUMNS)) parameter array from named (N,) or scalar values."""
    missing = set(PARAM_COLUMNS) - set(columns)
    extra = set(columns) - set(PARAM_COLUMNS)
    if missing or extra:
        raise ValueError(f"parameter columns: missing {sorted(missing)}, unknown {sorted(extra)}")
    out = np.empty((n, len(PARAM_COLUMNS)))
    for name, i in PARAM.items():
        out[:, i] = columns[name]
    return out
