"""Scenarios for the Python API: `load` with overrides, and `check`.

An override is what `--set KEY=VALUE` is on the command line: a dotted key of
the scenario (`payload.mass_kg`, `bodies.core.mass_kg`, `pairs.core-srb_1.
safe_distance_m`) and a value. The API writes a Python value as the TOML text
`--set` would be given, and loads the scenario with it, so the checks and the
error messages are those of `--set`, word for word.

`check` validates a scenario object changed in Python (`dataclasses.replace`):
it writes every difference from the scenario's file as such an override and
loads the file again with them.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from sepmj.core import scenario as scn
from sepmj.core import vpaths
from sepmj.core.errors import ScenarioError
from sepmj.core.schema import Scenario
from sepmj.core.vschema import VehicleScenario

AnyScenario = Scenario | VehicleScenario
"""A scenario of either format: the paper's three bodies, or a vehicle's N."""

Overrides = Mapping[str, Any] | Sequence[str] | None
"""Overrides: {"payload.mass_kg": 400.0}, or --set strings ["payload.mass_kg=400"]."""


def toml_value(v: Any, key: str = "") -> str:
    """A Python value as TOML text, as `--set KEY=TEXT` takes it.

    bool, int and float (numpy scalars too), str and Path, sequences and numpy
    arrays (TOML arrays), mappings and scenario dataclasses (inline tables).

    Raises:
        ScenarioError: for a value TOML cannot hold (None, an object).
    """
    if isinstance(v, bool | np.bool_):
        return "true" if v else "false"
    if isinstance(v, int | np.integer):
        return str(int(v))
    if isinstance(v, float | np.floating):
        x = float(v)
        return repr(x) if math.isfinite(x) else ("nan" if x != x else ("inf" if x > 0 else "-inf"))
    if isinstance(v, str | Path):
        return json.dumps(str(v), ensure_ascii=False)
    if dataclasses.is_dataclass(v) and not isinstance(v, type):
        return toml_value(to_raw(v), key)
    if isinstance(v, Mapping):
        items = (f"{json.dumps(str(k))} = {toml_value(x, f'{key}.{k}')}" for k, x in v.items())
        return "{" + ", ".join(items) + "}"
    if isinstance(v, np.ndarray):
        v = v.tolist()
    if isinstance(v, list | tuple):
        return "[" + ", ".join(toml_value(x, f"{key}[{i}]") for i, x in enumerate(v)) + "]"
    raise ScenarioError(
        "overrides", key, f"{v!r} has no TOML value (give a number, string, bool, or list)"
    )


def override_strings(overrides: Overrides = None, **kw: Any) -> list[str]:
    """Overrides as `--set` strings "KEY=TOML".

    Args:
        overrides: a mapping of dotted key -> value, or a sequence of
            "KEY=VALUE" strings exactly as `--set` takes them.
        **kw: more keys as keywords, "__" standing for the dot:
            payload__mass_kg=400.0 is "payload.mass_kg=400.0".
    """
    if overrides is None:
        items: list[str] = []
    elif isinstance(overrides, Mapping):
        items = [f"{k}={toml_value(v, k)}" for k, v in overrides.items()]
    elif isinstance(overrides, str):
        items = [overrides]
    else:
        items = [str(x) for x in overrides]
    for k, v in kw.items():
        key = k.replace("__", ".")
        items.append(f"{key}={toml_value(v, key)}")
    return items


def load(
    name_or_path: str | Path | None = None, overrides: Overrides = None, **kw: Any
) -> AnyScenario:
    """Load a scenario: a packaged one by name, or a TOML file, with overrides.

    Args:
        name_or_path: "paper" (the default, also None), "wake", "single",
            "staging", "fairing", "strapon", "paper-vehicle", "nesc-01", ...
            (`sepmj init --list`), or a scenario file's path.
        overrides: dotted key -> value, e.g. {"payload.mass_kg": 400.0,
            "analysis.times_after_release_s": [0.6, 3.0]}; or "KEY=VALUE"
            strings exactly as `--set` takes them. Values are in the scenario's
            units (SI; the key's suffix says which).
        **kw: more overrides as keywords, "__" for the dot:
            `load("paper", spring__stiffness_n_m=25000.0)`.

    Returns:
        A frozen `Scenario` (booster/payload/parachute format, or a [[bodies]]
        vehicle in its two-stage form: `sepmj.core.twostage`, e.g.
        "paper-vehicle", whose overrides are the vehicle's paths) or
        `VehicleScenario` (any other [[bodies]] vehicle), validated.

    Raises:
        ScenarioError: a `SepmjError` naming the file or override, the key and
            the reason: the message `--set` gives for the same override.
    """
    return scn.load(name_or_path, override_strings(overrides, **kw))


def to_raw(obj: Any) -> Any:
    """A scenario (or any part of one) as the TOML-shaped dict it loads from:
    tables as dicts, arrays as lists, absent optional values left out."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        out = {}
        for f in dataclasses.fields(obj):
            v = getattr(obj, f.name)
            if f.metadata.get("internal") or v is None:
                continue
            out[f.name] = to_raw(v)
        return out
    if isinstance(obj, Mapping):
        return {k: to_raw(v) for k, v in obj.items()}
    if isinstance(obj, np.ndarray):
        return to_raw(obj.tolist())
    if isinstance(obj, list | tuple):
        return [to_raw(v) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


class _Unsayable(Exception):
    """A change no override can say (a key removed)."""


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    return type(a) is type(b) and (a == b or (a != a and b != b))


def _diff(base: Any, new: Any, key: str, out: list[tuple[str, Any]]) -> None:
    """The (dotted key, new value) overrides that turn raw base into raw new."""
    if _same(base, new):
        return
    if isinstance(base, dict) and isinstance(new, dict):
        if set(base) - set(new):
            raise _Unsayable
        for k in new:
            sub = f"{key}.{k}" if key else k
            if k in base:
                _diff(base[k], new[k], sub, out)
            else:
                out.append((sub, new[k]))
        return
    if key in vpaths.NAMED and isinstance(base, list) and isinstance(new, list):
        names = [vpaths._raw_name(key, x) if isinstance(x, dict) else None for x in base]
        if names == [vpaths._raw_name(key, x) if isinstance(x, dict) else None for x in new] and (
            None not in names and len(set(names)) == len(names)
        ):
            for name, b, n in zip(names, base, new, strict=True):
                _diff(b, n, f"{key}.{name}", out)
            return
    out.append((key, new))


def _key(item: str) -> str:
    return item.partition("=")[0].strip()


def check(scenario: AnyScenario) -> AnyScenario:
    """Validate a scenario object exactly as `--set` validates an override.

    A scenario changed in Python (`dataclasses.replace`, `replace_path`) skips
    the loader's checks. `check` writes each value that differs from the
    scenario's file (and the overrides it was loaded with) as one more
    override, and loads the file with them: the same checks, the same message.
    A scenario that is not from a file is checked as a whole.

    Returns:
        The validated scenario, equal in value to `scenario` (numbers as
        floats, arrays as tuples), whose origin names the overrides.

    Raises:
        ScenarioError: e.g. "invalid scenario --set payload.mass_kg=-1.0 (on
            .../paper.toml): key 'payload.mass_kg': must be > 0, got -1.0".
        TypeError: for an object that is not a scenario.
    """
    if not isinstance(scenario, Scenario | VehicleScenario):
        raise TypeError(f"expected a Scenario or VehicleScenario, got {type(scenario).__name__}")
    origin = scenario.origin
    new = to_raw(scenario)
    if Path(origin.file).is_file():
        base = scn.load(origin.file, origin.overrides)
        changes: list[tuple[str, Any]] = []
        try:
            _diff(to_raw(base), new, "", changes)
        except _Unsayable:
            pass
        else:
            if not changes:
                return base
            # an earlier override of a changed key says what the change replaces:
            # drop it, so that an error names the change
            keep = [
                o
                for o in origin.overrides
                if not any(_key(o) == k or _key(o).startswith(k + ".") for k, _ in changes)
            ]
            if origin.vehicle_format:  # its two-stage form: the changes in the vehicle's paths
                changes = _vehicle_changes(scenario, changes)
            extra = [f"{k}={toml_value(v, k)}" for k, v in changes]
            return scn.load(origin.file, [*keep, *extra])
    try:
        sc = scn.from_dict(new, origin.file)
    except ScenarioError as e:
        raise scn.error_at(origin, e.key, e.reason) from None
    return dataclasses.replace(sc, origin=origin)


def _vehicle_changes(sc: Scenario, changes: list[tuple[str, Any]]) -> list[tuple[str, Any]]:
    """Changes to a vehicle's two-stage form sc (`sepmj.core.twostage`), in the
    vehicle file's own paths; a ScenarioError for one it has no path for."""
    from sepmj.core import twostage

    origin, vsc = sc.origin, scn.vehicle_form(sc)
    out = []
    for k, v in changes:
        back = twostage.vehicle_path(k, vsc)
        if back is None:
            raise scn.error_at(
                origin, k,
                "this scenario is a vehicle (its file has [[bodies]]) flown in its two-stage "
                "form, and its vehicle format has no key for this change: change the "
                "vehicle's own keys (sepmj.load(path, {'bodies.payload.mass_kg': ...}))",
            )  # fmt: skip
        out.append((back, v))
    return out


def resolve_scenario(scenario: AnyScenario | str | Path | None) -> AnyScenario:
    """A scenario argument of the API: an object (checked by `check`), or a
    name or path (loaded by `load`)."""
    if scenario is None or isinstance(scenario, str | Path):
        return load(scenario)
    return check(scenario)


def source(sc: AnyScenario) -> tuple[str, tuple[str, ...]]:
    """The (file, --set overrides) that load a checked scenario again, for the
    studies that keep a copy of it (a campaign directory, reliability.json)."""
    if not Path(sc.origin.file).is_file():
        raise ScenarioError(
            sc.origin.file,
            "",
            "a scenario built in Python has no file to keep with the study: load it from a "
            "file (sepmj.load) and change it there or with dataclasses.replace",
        )
    return sc.origin.file, tuple(sc.origin.overrides)
