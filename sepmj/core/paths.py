"""Where packaged resources live, for editable and non-editable installs alike:
the MJCF directory and the packaged scenarios (`resolve`: what a SCENARIO
argument names)."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from sepmj.core.errors import ScenarioError, SepmjError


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


def packaged_names() -> tuple[str, ...]:
    """Names of the scenarios shipped inside the package, sorted."""
    d = resources.files("sepmj") / "scenarios"
    return tuple(sorted(f.name[: -len(".toml")] for f in d.iterdir() if f.name.endswith(".toml")))


def packaged_scenario_path(name: str = "paper") -> Path:
    """Path of a scenario shipped inside the package.

    Raises:
        ScenarioError: for a name not shipped, listing the ones that are.
    """
    if name not in packaged_names():
        raise ScenarioError(
            name, "", f"no such packaged scenario (available: {', '.join(packaged_names())})"
        )
    return Path(str(resources.files("sepmj") / "scenarios" / f"{name}.toml"))


def resolve(path: str | Path | None) -> Path:
    """The file a SCENARIO argument names.

    None is the packaged paper case; an existing file is itself; a bare name
    (no directory, no .toml suffix) that is no file is a packaged scenario
    (`packaged_names`); anything else is taken as a path, to fail as not found.

    Raises:
        ScenarioError: a bare name that is neither a file nor packaged, listing
            the packaged scenarios.
    """
    if path is None:
        return packaged_scenario_path()
    p = Path(path)
    if p.exists() or p.suffix == ".toml" or len(p.parts) != 1:
        return p
    if str(p) in packaged_names():
        return packaged_scenario_path(str(p))
    raise ScenarioError(
        str(p),
        "",
        "no such file, and no packaged scenario of that name "
        f"(available: {', '.join(packaged_names())}; `sepmj init --list` lists them)",
    )
