"""Dotted paths into a vehicle scenario, by name: `bodies.core.mass_kg`.

The arrays of a `VehicleScenario` (bodies, sites, welds, joints, springs,
thrusters, pairs) are addressed by their members' names, not their indices,
so a path keeps meaning the same thing when a body is added or reordered:

* `bodies.NAME.FIELD`, `bodies.NAME.aero.FIELD`, `bodies.NAME.geometry.FIELD`,
  `bodies.NAME.placement.FIELD`;
* `welds.NAME.FIELD`, `joints.NAME.FIELD`, `springs.NAME.FIELD`,
  `thrusters.NAME.FIELD`, `parachutes.NAME.FIELD`, `sites.NAME.FIELD`;
* `pairs.A-B.FIELD`, `wakes.LEADER-FOLLOWER.FIELD`;
* the single sections as in today's format: `separation.mach`,
  `environment.latitude_deg`, `analysis.safe_distance_m`, ...; and
  `geodetic.lat_deg`, `geodetic.alt_m`, ... on the WGS-84 Earth.
"""

from __future__ import annotations

import dataclasses
import typing
from typing import Any

from sepmj.core.schema import scalar_paths as _scalar_paths

NAMED = (
    "bodies", "sites", "welds", "joints", "springs", "thrusters", "parachutes", "pairs", "wakes",
)  # fmt: skip
SINGLE = ("separation", "geodetic", "environment", "integration", "analysis")


def member_name(item: Any) -> str:
    """The name a member of a named array is addressed by."""
    return item.name


def scalar_paths(sc: Any) -> list[str]:
    """Every float leaf of a vehicle scenario, by name (sorted)."""
    out: list[str] = []
    for sec in NAMED:
        for item in getattr(sc, sec):
            out += _item_paths(item, f"{sec}.{member_name(item)}.")
    for sec in SINGLE:
        if getattr(sc, sec) is not None:  # [separation] and [geodetic] are optional
            out += _scalar_paths(getattr(sc, sec), f"{sec}.")
    return sorted(out)


def _item_paths(item: Any, prefix: str) -> list[str]:
    hints = typing.get_type_hints(type(item))
    out: list[str] = []
    for f in dataclasses.fields(item):
        v = getattr(item, f.name)
        if dataclasses.is_dataclass(v):
            out += _item_paths(v, prefix + f.name + ".")
        elif hints[f.name] is float:
            out.append(prefix + f.name)
    return out


def _split(path: str) -> tuple[str, str | None, list[str]]:
    parts = path.split(".")
    if parts[0] in NAMED:
        if len(parts) < 3:
            raise KeyError(path)
        return parts[0], parts[1], parts[2:]
    return parts[0], None, parts[1:]


def _index(sc: Any, sec: str, name: str, path: str) -> int:
    for i, item in enumerate(getattr(sc, sec)):
        if member_name(item) == name:
            return i
    raise KeyError(path)


def get_path(sc: Any, path: str) -> Any:
    """The value at a named dotted path. Raises KeyError if there is none."""
    sec, name, rest = _split(path)
    node = getattr(sc, sec) if name is None else getattr(sc, sec)[_index(sc, sec, name, path)]
    try:
        for s in rest:
            node = getattr(node, s)
    except AttributeError:
        raise KeyError(path) from None
    return node


def _replace(node: Any, rest: list[str], value: Any) -> Any:
    if not rest:
        return value
    return dataclasses.replace(node, **{rest[0]: _replace(getattr(node, rest[0]), rest[1:], value)})


def replace_path(sc: Any, path: str, value: Any) -> Any:
    """A copy of sc with the leaf at a named dotted path replaced."""
    sec, name, rest = _split(path)
    if name is None:
        return dataclasses.replace(sc, **{sec: _replace(getattr(sc, sec), rest, value)})
    items = list(getattr(sc, sec))
    i = _index(sc, sec, name, path)
    items[i] = _replace(items[i], rest, value)
    return dataclasses.replace(sc, **{sec: tuple(items)})


def raw_node(raw: dict, parts: list[str]) -> tuple[dict, str] | None:
    """For a --set override on a raw TOML dict: the table that holds the key
    parts[-1], found by name through named arrays; None if parts do not go
    through one (the caller then walks sections as usual)."""
    if len(parts) < 3 or parts[0] not in NAMED or not isinstance(raw.get(parts[0]), list):
        return None
    for item in raw[parts[0]]:
        if isinstance(item, dict) and _raw_name(parts[0], item) == parts[1]:
            node = item
            for s in parts[2:-1]:
                node = node.setdefault(s, {})
                if not isinstance(node, dict):
                    return None
            return node, parts[-1]
    return None


def _raw_name(sec: str, item: dict) -> str | None:
    if sec == "pairs":
        return f"{item.get('a')}-{item.get('b')}"
    if sec == "wakes":
        return f"{item.get('leader')}-{item.get('follower')}"
    return item.get("name")
