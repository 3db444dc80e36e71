"""sepmj: stage separation analysis on MuJoCo.

The Python API (`sepmj.api`, every name here): `load` a scenario with
overrides, `simulate` one separation, and the studies `fosm`, `monte_carlo`,
`reliability` and `sensitivity`, each returning a frozen result whose tables
and statistics are attributes. Lower down: `Engine` runs N worlds of a
scenario in one batch, `build` compiles its model.

Names are imported lazily, so that `import sepmj` (and the command line) can
choose MuJoCo's OpenGL backend before MuJoCo is imported.
"""

from __future__ import annotations

import importlib

__version__ = "0.1.0"

_API = {
    # the facade (sepmj.api)
    "load": "sepmj.api",
    "check": "sepmj.api",
    "simulate": "sepmj.api",
    "fosm": "sepmj.api",
    "monte_carlo": "sepmj.api",
    "reliability": "sepmj.api",
    "sensitivity": "sepmj.api",
    "SimulationResult": "sepmj.api",
    "BodyTrajectory": "sepmj.api",
    "FosmResult": "sepmj.api",
    "MonteCarloResult": "sepmj.api",
    "ReliabilityResult": "sepmj.api",
    "SensitivityResult": "sepmj.api",
    # the scenario types and errors
    "Scenario": "sepmj.core.schema",
    "VehicleScenario": "sepmj.core.vschema",
    "ScenarioError": "sepmj.core.errors",
    "SepmjError": "sepmj.core.errors",
    # the engine, for batches of worlds
    "Engine": "sepmj.sim.engine",
    "RunResult": "sepmj.sim.engine",
    "Vehicle": "sepmj.sim.model",
    "build": "sepmj.sim.model",
}

__all__ = sorted(_API)


def __getattr__(name: str):
    if name in _API:
        return getattr(importlib.import_module(_API[name]), name)
    raise AttributeError(f"module 'sepmj' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *_API])
