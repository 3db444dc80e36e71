"""Scenario files: TOML into frozen, typed, validated dataclasses (SI units).

A scenario is the single source of every number a run uses. The packaged default
is the seed paper's case (`sepmj/scenarios/paper.toml`); `packaged_names` lists
every shipped one (`wake.toml`: the paper case with the wake on), and a SCENARIO
argument may name one (`resolve`). Loading is strict:

* an unknown key, a wrong type, a missing required key, a NaN or infinity, a
  non-physical value (mass <= 0, stroke <= 0, inertia violating the triangle
  inequality, tables not strictly increasing) each raise `ScenarioError` naming the
  file, the dotted key and the reason;
* `--set section.key=value` overrides go through the same checks.

The dataclasses themselves, and the dotted-path helpers, are in
`sepmj.core.schema`; they are importable from here too.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
import types
import typing
from pathlib import Path
from typing import Any

from sepmj.core.errors import ScenarioError
from sepmj.core.paths import (  # noqa: F401  (re-exported: scenario.resolve, ...)
    packaged_names,
    packaged_scenario_path,
    resolve,
)
from sepmj.core.schema import (
    Aero,
    AeroSet,
    Analysis,
    Clamp,
    Environment,
    Integration,
    Origin,
    Parachute,
    Scenario,
    Separation,
    Spring,
    Stage,
    Table1,
    Table2,
    Thrust,
    Wake,
    Wind,
    get_path,
    replace_path,
    scalar_paths,
)
from sepmj.core.validation import validate

# ----------------------------------------------------------------------------
# Loading


def copy_inputs(
    path: str | Path | None, sc: Scenario, overrides: typing.Sequence[str]
) -> tuple[Path, tuple[str, ...]]:
    """What a campaign or sweep directory keeps to rebuild sc from its own copy.

    Args:
        path: the scenario file given (None: the packaged paper case).
        sc: that file loaded with `overrides`.
        overrides: the --set overrides applied.

    Returns:
        (the file to copy, the overrides to record). A model found next to the
        original file is pinned by its absolute path, since the copy lives
        elsewhere.
    """
    src = resolve(path)
    ov = list(overrides)
    if not hasattr(sc, "mjcf"):  # a vehicle: its bodies' CSV tables, by absolute path
        for b in sc.bodies:
            csv_path = b.aero.table_csv if b.aero is not None else ""
            if csv_path and Path(csv_path).is_absolute():
                ov.append(f'bodies.{b.name}.aero.table_csv="{csv_path}"')
        return src, tuple(ov)
    if sc.origin.vehicle_format:  # a vehicle in its two-stage form: the vehicle's paths
        for stage in AERO_STAGES:
            csv_path = getattr(sc.aero, stage).table_csv
            if csv_path and Path(csv_path).is_absolute():
                ov.append(f'bodies.{stage}.aero.table_csv="{csv_path}"')
        return src, tuple(ov)
    if Path(sc.mjcf).is_absolute():
        ov.append(f'mjcf="{sc.mjcf}"')
    for stage in AERO_STAGES:  # CSV tables next to the original file, by absolute path
        csv_path = getattr(sc.aero, stage).table_csv
        if csv_path:
            ov.append(f'aero.{stage}.table_csv="{csv_path}"')
    return src, tuple(ov)


def load(path: str | Path | None = None, overrides: typing.Sequence[str] = ()) -> Scenario:
    """Load, override and validate a scenario.

    Args:
        path: a TOML file, or the name of a packaged scenario (`resolve`);
            None for the packaged paper case.
        overrides: "section.key=value" strings; value is parsed as TOML, else a string.

    Raises:
        ScenarioError: naming the file, the key and the reason.
    """
    p = resolve(path)
    fname = str(p)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError(fname, "", "file not found") from None
    except IsADirectoryError:
        raise ScenarioError(fname, "", "is a directory, not a TOML file") from None
    except (OSError, UnicodeDecodeError) as e:
        raise ScenarioError(fname, "", f"cannot be read ({e})") from None
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ScenarioError(fname, "", f"malformed TOML: {e}") from None
    for item in overrides:
        apply_override(raw, item)
    mj = raw.get("mjcf")
    if isinstance(mj, str) and not Path(mj).is_absolute() and (p.parent / mj).is_file():
        raw["mjcf"] = str((p.parent / mj).resolve())  # relative to the scenario file
    origin = Origin(fname, tuple(overrides))
    try:
        _read_aero_csv(raw, p.parent, fname)
    except ScenarioError as e:
        if e.file != fname:  # the CSV file's own error: its file, line and column
            raise
        raise error_at(origin, e.key, e.reason) from None
    try:
        sc = from_dict(raw, fname)
    except ScenarioError as e:
        raise error_at(origin, e.key, e.reason) from None
    if "bodies" in raw and isinstance(sc, Scenario):  # a vehicle in its two-stage form
        origin = dataclasses.replace(origin, vehicle_format=True)
    return dataclasses.replace(sc, origin=origin)


def vehicle_form(sc):
    """The vehicle scenario of a vehicle loaded in its two-stage form
    (`Origin.vehicle_format`, `sepmj.core.twostage`): its file and overrides
    loaded for the general engine; any other scenario itself."""
    if not getattr(sc.origin, "vehicle_format", False):
        return sc
    return load(sc.origin.file, [*sc.origin.overrides, "integration.engine=general"])


AERO_STAGES = ("booster", "payload")
_AERO_TABLE_KEYS = ("mach", "alpha_deg", "ca", "cn", "cm", "cmq", "clp", "cl0")


def _aero_sections(raw: dict) -> list[tuple[dict, str]]:
    """(the raw aero section, its table_csv key) of each stage ([aero.booster],
    [aero.payload]) and each vehicle body ([bodies.aero]) that names a CSV file."""
    out = []
    aero = raw.get("aero")
    for stage in AERO_STAGES if isinstance(aero, dict) else ():
        out.append((aero.get(stage), f"aero.{stage}.table_csv"))
    bodies = raw.get("bodies")
    for i, b in enumerate(bodies if isinstance(bodies, list) else ()):
        if isinstance(b, dict):
            out.append((b.get("aero"), f"{_member_key('bodies', b, i)}.aero.table_csv"))
    return [(t, key) for t, key in out if isinstance(t, dict) and "table_csv" in t]


def _read_aero_csv(raw: dict, base: Path, fname: str) -> None:
    """Fill the tables of each stage's and each body's `table_csv` into raw, in
    place; the path becomes absolute (a relative one is relative to the scenario
    file)."""
    from sepmj.core import aerocsv

    for t, key in _aero_sections(raw):
        if not isinstance(t["table_csv"], str) or not t["table_csv"]:
            raise ScenarioError(fname, key, f"expected a CSV file's path, got {t['table_csv']!r}")
        inline = [k for k in _AERO_TABLE_KEYS if k in t]
        if inline:
            raise ScenarioError(
                fname,
                key,
                f"conflicts with the inline table {inline[0]!r} beside it (the tables come "
                f"from the CSV file): remove the inline {inline[0]!r} or table_csv",
            )
        path = Path(t["table_csv"])
        path = (path if path.is_absolute() else base / path).resolve()
        t.update(aerocsv.read_table(path, key))
        t["table_csv"] = str(path)


def error_at(origin: Origin, key: str, reason: str) -> ScenarioError:
    """The ScenarioError for key of a scenario loaded from origin.

    It names the --set override that gave the key, if one did, else the file:
    the same message whether the check runs at load or later (`sepmj.sim.model`
    checks the stages' CGs against the MJCF geometry).
    """
    for item in origin.overrides:
        k = item.partition("=")[0].strip()
        if key == k or key.startswith(k + "."):
            return ScenarioError(f"--set {item.strip()} (on {origin.file})", key, reason)
    return ScenarioError(origin.file, key, reason)


def apply_override(raw: dict, item: str) -> None:
    """Apply one "a.b.c=value" override to a raw TOML dict, in place."""
    if "=" not in item:
        raise ScenarioError("--set", item, "expected section.key=value")
    key, _, value = item.partition("=")
    key = key.strip()
    parts = key.split(".")
    if not key or any(not s for s in parts):
        raise ScenarioError("--set", key, "expected a dotted key such as booster.mass_kg")
    try:
        parsed = tomllib.loads(f"v = {value}")["v"]
    except tomllib.TOMLDecodeError:
        parsed = value
    from sepmj.core import vpaths

    found = vpaths.raw_node(raw, parts)  # through a named array: bodies.core.mass_kg
    if found is not None:
        found[0][found[1]] = parsed
        return
    node = raw
    for s in parts[:-1]:
        nxt = node.setdefault(s, {})
        if not isinstance(nxt, dict):
            raise ScenarioError("--set", key, f"'{s}' is a value, not a section")
        node = nxt
    node[parts[-1]] = parsed


def from_dict(raw: dict, fname: str = "<dict>") -> Scenario:
    """Build and validate a Scenario from a raw (TOML-shaped) dict: a vehicle
    scenario (`sepmj.core.vschema.VehicleScenario`) if it has `[[bodies]]`."""
    if "bodies" in raw:
        from sepmj.core.vschema import VehicleScenario
        from sepmj.core.vvalidate import validate_vehicle

        vsc = _build(VehicleScenario, raw, "", fname)
        validate_vehicle(vsc, fname)
        from sepmj.core.twostage import engine_form

        return engine_form(vsc, fname)
    sc = _build(Scenario, raw, "", fname)
    validate(sc, fname)
    return sc


def _type_name(tp: Any) -> str:
    return {
        float: "a number",
        int: "an integer",
        bool: "true or false",
        str: "a string",
        Table1: "an array of numbers",
        Table2: "an array of arrays of numbers",
    }.get(tp, getattr(tp, "__name__", str(tp)))


def _convert(tp: Any, value: Any, key: str, fname: str) -> Any:
    if typing.get_origin(tp) is types.UnionType and type(None) in typing.get_args(tp):
        inner = [a for a in typing.get_args(tp) if a is not type(None)][0]
        return _convert(inner, value, key, fname)
    bad = ScenarioError(fname, key, f"expected {_type_name(tp)}, got {value!r}")
    if tp is bool:
        if not isinstance(value, bool):
            raise bad
        return value
    if tp is str:
        if not isinstance(value, str):
            raise bad
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise bad
        return value
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise bad
        v = float(value)
        if not math.isfinite(v):
            raise ScenarioError(fname, key, f"must be finite, got {value!r}")
        return v
    if tp == Table1:
        if not isinstance(value, list):
            raise bad
        return tuple(_convert(float, v, f"{key}[{i}]", fname) for i, v in enumerate(value))
    if tp == Table2:
        if not isinstance(value, list) or not all(isinstance(r, list) for r in value):
            raise bad
        return tuple(_convert(Table1, r, f"{key}[{i}]", fname) for i, r in enumerate(value))
    raise TypeError(tp)  # pragma: no cover - a programming error


def _build(cls: type, raw: Any, prefix: str, fname: str) -> Any:
    if not isinstance(raw, dict):
        raise ScenarioError(fname, prefix.rstrip("."), f"expected a table (section), got {raw!r}")
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if not f.metadata.get("internal")}
    unknown = sorted(set(raw) - set(fields))
    if unknown:
        key = prefix + unknown[0]
        import difflib

        close = difflib.get_close_matches(unknown[0], list(fields), n=1)
        hint = f"; did you mean '{close[0]}'?" if close else ""
        raise ScenarioError(fname, key, f"unknown key{hint} (known: {', '.join(fields)})")
    kwargs = {}
    for name, f in fields.items():
        key = prefix + name
        tp = hints[name]
        if name not in raw:
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                raise ScenarioError(fname, key, "required key is missing")
            continue
        value = raw[name]
        if typing.get_origin(tp) is types.UnionType:  # an optional section: X | None
            inner = [a for a in typing.get_args(tp) if a is not type(None)]
            if len(inner) == 1 and dataclasses.is_dataclass(inner[0]):
                tp = inner[0]
        if typing.get_origin(tp) is tuple and dataclasses.is_dataclass(typing.get_args(tp)[0]):
            if not isinstance(value, list):
                raise ScenarioError(fname, key, "expected an array of tables ([[...]])")
            item = typing.get_args(tp)[0]
            kwargs[name] = tuple(
                _build(item, v, f"{_member_key(key, v, i)}.", fname) for i, v in enumerate(value)
            )
        elif dataclasses.is_dataclass(tp):
            kwargs[name] = _build(tp, value, key + ".", fname)
        else:
            kwargs[name] = _convert(tp, value, key, fname)
            _check(f, kwargs[name], key, fname)
    return cls(**kwargs)


def _member_key(key: str, v: Any, i: int) -> str:
    """The key of member i of an array of tables: by name in a vehicle's named
    arrays (bodies.core, pairs.core-srb_1; `sepmj.core.vpaths`), else key[i]."""
    from sepmj.core import vpaths

    if key in vpaths.NAMED and isinstance(v, dict):
        name = vpaths._raw_name(key, v)
        if isinstance(name, str) and name and "None" not in name.split("-"):
            return f"{key}.{name}"
    return f"{key}[{i}]"


def _check(f: dataclasses.Field, v: Any, key: str, fname: str) -> None:
    check = f.metadata.get("check")
    if check is None:
        return
    if check == "positive" and not v > 0:
        raise ScenarioError(fname, key, f"must be > 0, got {v!r}")
    if check == "nonnegative" and not v >= 0:
        raise ScenarioError(fname, key, f"must be >= 0, got {v!r}")
    if isinstance(check, tuple) and check[0] == "range":
        lo, hi = check[1], check[2]
        if not lo <= v <= hi:
            raise ScenarioError(fname, key, f"must lie in [{lo}, {hi}], got {v!r}")


__all__ = [
    "Aero",
    "AeroSet",
    "Analysis",
    "Clamp",
    "Environment",
    "Integration",
    "Parachute",
    "Scenario",
    "Separation",
    "Spring",
    "Stage",
    "Thrust",
    "Wake",
    "Wind",
    "get_path",
    "error_at",
    "load",
    "packaged_names",
    "packaged_scenario_path",
    "resolve",
    "replace_path",
    "scalar_paths",
]
