"""sepmj's Python API: a small, stable facade for notebooks and scripts.

    import sepmj

    sc = sepmj.load("paper", {"spring.stiffness_n_m": 25000.0})
    run = sepmj.simulate(sc)           # summary, trajectories as arrays, plot()
    run.summary["analysis_times"][0]["d_rel_m"]
    run.bodies["payload"].pos_m        # (T, 3), m
    sepmj.fosm(sc).table["std"]        # sigma per output and analysis time
    sepmj.monte_carlo(sc, runs=200).p_unsafe
    sepmj.reliability(sc, "d_rel@3<safe", method="form").beta
    sepmj.sensitivity(sc, runs=256).total_order

Every function takes a scenario object, or a packaged scenario's name or a
file's path. An object changed in Python (`dataclasses.replace`) is validated
as `--set` would validate the change (`check`), with the same message. The
command line (`sepmj simulate`, `fosm`, `mc`, `reliability`, `sensitivity`)
runs these same functions and writes their results to files.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

# Each name's module, imported on first use: `sepmj COMMAND --help` reads
# `sepmj.api.defaults` without loading the studies (numpy, scipy, the engine).
_NAMES = {
    "ReliabilityResult": "sepmj.api.risk",
    "SensitivityResult": "sepmj.api.risk",
    "reliability": "sepmj.api.risk",
    "sensitivity": "sepmj.api.risk",
    "AnyScenario": "sepmj.api.scenarios",
    "check": "sepmj.api.scenarios",
    "load": "sepmj.api.scenarios",
    "override_strings": "sepmj.api.scenarios",
    "to_raw": "sepmj.api.scenarios",
    "BodyTrajectory": "sepmj.api.simulation",
    "SimulationResult": "sepmj.api.simulation",
    "simulate": "sepmj.api.simulation",
    "FosmResult": "sepmj.api.studies",
    "MonteCarloResult": "sepmj.api.studies",
    "fosm": "sepmj.api.studies",
    "monte_carlo": "sepmj.api.studies",
}

if TYPE_CHECKING:
    from sepmj.api.risk import ReliabilityResult, SensitivityResult, reliability, sensitivity
    from sepmj.api.scenarios import AnyScenario, check, load, override_strings, to_raw
    from sepmj.api.simulation import BodyTrajectory, SimulationResult, simulate
    from sepmj.api.studies import FosmResult, MonteCarloResult, fosm, monte_carlo

__all__ = [
    "AnyScenario",
    "BodyTrajectory",
    "FosmResult",
    "MonteCarloResult",
    "ReliabilityResult",
    "SensitivityResult",
    "SimulationResult",
    "check",
    "fosm",
    "load",
    "monte_carlo",
    "override_strings",
    "reliability",
    "sensitivity",
    "simulate",
    "to_raw",
]


def __getattr__(name: str):
    if name in _NAMES:
        value = getattr(importlib.import_module(_NAMES[name]), name)
        globals()[name] = value  # once: later look-ups skip this hook
        return value
    raise AttributeError(f"module 'sepmj.api' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *_NAMES])
