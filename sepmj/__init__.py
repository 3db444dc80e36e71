"""sepmj: stage separation analysis on MuJoCo.

Public API: load a scenario, build its model, run N worlds through the batch
engine. Names are imported lazily, so that `import sepmj` (and the command
line) can choose MuJoCo's OpenGL backend before MuJoCo is imported.
"""

from __future__ import annotations

import importlib

__version__ = "0.1.0"

_API = {
    "Engine": "sepmj.sim.engine",
    "RunResult": "sepmj.sim.engine",
    "simulate": "sepmj.sim.engine",
    "ScenarioError": "sepmj.core.errors",
    "SepmjError": "sepmj.core.errors",
    "Vehicle": "sepmj.sim.model",
    "build": "sepmj.sim.model",
    "Scenario": "sepmj.core.scenario",
    "load": "sepmj.core.scenario",
}

__all__ = sorted(_API)


def __getattr__(name: str):
    if name in _API:
        return getattr(importlib.import_module(_API[name]), name)
    raise AttributeError(f"module 'sepmj' has no attribute {name!r}")
