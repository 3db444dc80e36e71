"""Shared helpers: scenario variants of the packaged paper case, and the tools."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

from sepmj.core import scenario

VACUUM = [
    "environment.atmosphere=false",
    "environment.gravity=false",
    "environment.earth_rotation=false",
    "environment.wind=false",
    "thrust.level_n=0.0",
]


def load_tool(name: str):
    """The module tools/NAME.py (tools are scripts, not a package).

    It is registered in sys.modules while it runs, as an import would: a dataclass
    looks its module up there.
    """
    path = Path(__file__).resolve().parents[1] / "tools" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


def variant(*sets: str):
    """The paper case with --set style overrides applied."""
    return scenario.load(None, list(sets))


@pytest.fixture(scope="session", autouse=True)
def quiet_mujoco():
    """Tests make worlds diverge on purpose: keep MuJoCo's warnings off the
    console and out of a MUJOCO_LOG.TXT in the working directory, as the CLI does."""
    from sepmj.sim.mjlog import quiet_mujoco

    quiet_mujoco()


@pytest.fixture(scope="session")
def paper():
    return scenario.load()
