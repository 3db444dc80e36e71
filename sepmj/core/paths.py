"""Where packaged resources live, for editable and non-editable installs alike."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from sepmj.core.errors import SepmjError


def mjcf_dir() -> Path:
    """The mjcf/ directory: inside the wheel (sepmj/mjcf) or at the repository root."""
    packaged = Path(str(resources.files("sepmj"))) / "mjcf"
    if packaged.is_dir():
        return packaged
    repo = Path(__file__).resolve().parents[2] / "mjcf"
    if repo.is_dir():
        return repo
    raise SepmjError("cannot find the MJCF directory (mjcf/); is sepmj installed correctly?")


def mjcf_path(name: str) -> Path:
    """Resolve a scenario's `mjcf` entry.

    An absolute path is taken as it is (`scenario.load` makes a path relative to
    the scenario file absolute); any other name is a packaged file in mjcf/. The
    current directory is never searched, so a stray scene.xml cannot hijack a run.
    """
    p = Path(name)
    if p.is_absolute():
        if p.is_file():
            return p
        raise SepmjError(f"MJCF file '{name}' not found")
    q = mjcf_dir() / name
    if q.is_file():
        return q
    raise SepmjError(
        f"MJCF file '{name}' not found (looked next to the scenario file and in {mjcf_dir()})"
    )
