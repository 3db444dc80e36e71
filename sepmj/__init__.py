"""sepmj: stage separation analysis on MuJoCo.

Public API: load a scenario, build its model, run N worlds through the batch
engine, summarise.
"""

from sepmj.engine import Engine, RunResult, simulate
from sepmj.errors import ScenarioError, SepmjError
from sepmj.model import Vehicle, build
from sepmj.scenario import Scenario, load

__version__ = "0.1.0"

__all__ = [
    "Engine",
    "RunResult",
    "Scenario",
    "ScenarioError",
    "SepmjError",
    "Vehicle",
    "build",
    "load",
    "simulate",
]
