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

import hashlib
import importlib
import os
import sys
from pathlib import Path


def _numba_cache_dir() -> None:
    """Point numba's on-disk cache at a directory named by the jitted code's sources.

    numba's cache (`cache=True`) keys a compiled kernel on its own source file: a
    kernel that inlines a jitted function of another module keeps its old machine
    code when only that module changes (seen: a change to physics/wake.py left the
    fused force pass of sim/stepforces.py, and every result, on the old wake
    ratio). Unless NUMBA_CACHE_DIR is set, or numba is already imported, the cache
    lives under ~/.cache/sepmj/numba/<hash of every physics/ and sim/ source>, so
    any change to them compiles afresh (once).
    """
    if "NUMBA_CACHE_DIR" in os.environ or "numba" in sys.modules:
        return
    root = Path(__file__).resolve().parent
    h = hashlib.sha256()
    try:
        for f in sorted([*(root / "physics").glob("*.py"), *(root / "sim").rglob("*.py")]):
            h.update(str(f.relative_to(root)).encode())
            h.update(f.read_bytes())
        base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    except OSError:
        return  # numba's own default: __pycache__ beside the sources
    os.environ["NUMBA_CACHE_DIR"] = str(base / "sepmj" / "numba" / h.hexdigest()[:16])


_numba_cache_dir()

__version__ = "0.4.0"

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
