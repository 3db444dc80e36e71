"""sepmj: stage separation analysis on MuJoCo.

Public API: load a scenario, build its model, run N worlds through the batch
engine. Names are imported lazily, so that `import sepmj` (and the command
line) can choose MuJoCo's OpenGL backend before MuJoCo is imported.
"""

from __future__ import annotations

import importlib

__version__ = "0.1.0"

_API = {
    "Engine": "sepmj.engine",
    "RunResult": "sepmj.engine",
    "simulate": "sepmj.engine",
    "ScenarioError": "sepmj.errors",
    "SepmjError": "sepmj.errors",
    "Vehicle": "sepmj.model",
    "build": "sepmj.model",
    "Scenario": "sepmj.scenario",
    "load": "sepmj.scenario",
}

__all__ = sorted(_API)


def __getattr__(name: str):
    if name in _API:
        return getattr(importlib.import_module(_API[name]), name)
    raise AttributeError(f"module 'sepmj' has no attribute {name!r}")
