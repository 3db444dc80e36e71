"""Every MJCF element the engine resolves by name, checked in one place.

`REQUIRED` lists them: the three bodies and their joints, the sites where forces
act and the spring seats, the spring and riser tendons, the clamp weld, the
clearance sensor, the collision geometry of each stage (bounding radii and the
clearance sensor need at least one collision geom per stage) and the geometry
constants (`<numeric>`) the model builder moves body frames with. `check` runs
on the freshly parsed MjSpec, before any number is applied or anything
compiled, and raises `MjcfError` naming the MJCF file, the element (its kind and
name) and what was expected, so that a renamed or missing element is bad input
(exit 2), never an `AttributeError` deep in the set-up.

`sepmj.sim.model` takes its name lists from here (`names`), so an element the
engine starts to need is added to this list, and `tests/test_mjcf_required.py`
removes each listed element in turn.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import mujoco

from sepmj.core.errors import SepmjError

FREE, SLIDE = mujoco.mjtJoint.mjJNT_FREE, mujoco.mjtJoint.mjJNT_SLIDE


@dataclass(frozen=True)
class Required:
    """One element the engine needs.

    Attributes:
        kind: "body", "joint", "site", "tendon", "equality", "sensor", "numeric",
            or "collision geom" (name is then the body that must hold one).
        name: the element's name in the MJCF.
        expect: what it must be, in words (the error message's "expected ...").
        body: for joints and sites, the body it must belong to; for an
            equality or sensor, "body1 body2".
    """

    kind: str
    name: str
    expect: str
    body: str = ""


def _j(name: str, body: str, what: str) -> Required:
    return Required("joint", name, what, body)


def _s(name: str, body: str, what: str) -> Required:
    return Required("site", name, what, body)


def _g(body: str) -> Required:
    return Required(
        "collision geom",
        body,
        f"at least one collision geom (contype or conaffinity non-zero) in body '{body}', "
        "for the clearance",
    )


STAGES = "booster payload"  # an equality's or sensor's two bodies
REQUIRED: tuple[Required, ...] = (
    Required("body", "booster", "the stage 1 body (a freejoint body)"),
    Required("body", "payload", "the stage 2 body (a freejoint body)"),
    Required("body", "chute", "the parachute point mass (three slide joints)"),
    _j("booster", "booster", "the free joint of body 'booster'"),
    _j("payload", "payload", "the free joint of body 'payload'"),
    _j("chute_x", "chute", "a slide joint of body 'chute' (world x)"),
    _j("chute_y", "chute", "a slide joint of body 'chute' (world y)"),
    _j("chute_z", "chute", "a slide joint of body 'chute' (world z)"),
    # Site order is the order the engine's kinematics layout uses.
    _s("booster_spring_seat", "booster", "the spring's seat on the booster"),
    _s("booster_nozzle", "booster", "the point the residual thrust acts at"),
    _s("booster_aero_ref", "booster", "the booster's aerodynamic reference point"),
    _s("payload_spring_seat", "payload", "the spring's seat on the payload"),
    _s("payload_riser_attach", "payload", "the riser's attachment point on the payload"),
    _s("payload_chute_stowage", "payload", "the stowed parachute's point"),
    _s("payload_aero_ref", "payload", "the payload's aerodynamic reference point"),
    _s("chute_apex", "chute", "the riser's end at the parachute"),
    Required("tendon", "spring", "the separation spring, a spatial tendon between the seats"),
    Required("tendon", "riser", "the riser, a spatial tendon from the payload to the chute"),
    Required("equality", "clamp", "the clamp, a weld of bodies booster and payload", STAGES),
    Required("sensor", "clearance", "a distance sensor of bodies booster and payload", STAGES),
    _g("booster"),
    _g("payload"),
    Required("numeric", "booster_x_cg", "the booster x_cg its geometry is drawn for, m"),
    Required("numeric", "payload_x_cg", "the payload x_cg its geometry is drawn for, m"),
    Required("numeric", "payload_length", "the payload stage's length, m"),
    Required("numeric", "stage_gap", "the clamped gap between the stages, m"),
)


def names(kind: str) -> tuple[str, ...]:
    """The required names of one kind, in REQUIRED's order."""
    return tuple(r.name for r in REQUIRED if r.kind == kind)


class MjcfError(SepmjError):
    """An MJCF file lacks, or has the wrong form of, an element the engine needs.

    Attributes:
        file: the MJCF file the scenario names; kind, name: the element;
        problem: what is wrong; expect: what was expected.
    """

    def __init__(
        self, file: str, kind: str, name: str, problem: str, expect: str, more: int = 0
    ) -> None:
        self.file, self.kind, self.name = file, kind, name
        self.problem, self.expect = problem, expect
        inc = _includes(Path(file))
        where = f"{file} (with {', '.join(inc)})" if inc else file
        tail = f" ({more} more required elements are missing or wrong)" if more else ""
        super().__init__(f"MJCF {where}: {kind} '{name}' {problem}; expected {expect}{tail}")


def _includes(path: Path) -> list[str]:
    """The files path includes, for the message (none if it cannot be parsed)."""
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError):
        return []
    return [e.get("file", "") for e in root.iter("include") if e.get("file")]


def _parent(el) -> str:
    return getattr(el.parent, "name", "") if el.parent is not None else ""


def _problem(spec: mujoco.MjSpec, r: Required) -> str | None:
    """What is wrong with requirement r in spec, or None."""
    if r.kind == "collision geom":
        b = spec.body(r.name)
        if b is None:
            return "has no body to hold it"
        if not any(g.contype or g.conaffinity for g in b.geoms):
            return "is missing (the body has no collision geom)"
        return None
    if r.kind == "numeric":
        n = spec.numeric(r.name)
        if n is None:
            return "is missing"
        return None if len(n.data) >= 1 else "has no value"
    el = {
        "body": spec.body,
        "joint": spec.joint,
        "site": spec.site,
        "tendon": spec.tendon,
        "equality": spec.equality,
        "sensor": spec.sensor,
    }[r.kind](r.name)
    if el is None:
        return "is missing"
    if r.kind in ("joint", "site") and _parent(el) != r.body:
        return f"is in body '{_parent(el)}'"
    if r.kind == "joint":
        want = FREE if r.body in ("booster", "payload") else SLIDE
        if el.type != want:
            return f"is a {el.type.name[6:].lower()} joint"
    if r.kind == "equality":
        if el.type != mujoco.mjtEq.mjEQ_WELD or f"{el.name1} {el.name2}" != r.body:
            return f"is a {el.type.name[5:].lower()} of '{el.name1}' and '{el.name2}'"
    if r.kind == "sensor":
        pair = f"{el.objname} {el.refname}"
        if el.type != mujoco.mjtSensor.mjSENS_GEOMDIST or pair != r.body:
            return f"is a {el.type.name[7:].lower()} sensor of '{el.objname}', '{el.refname}'"
    return None


def check(spec: mujoco.MjSpec, path: Path | str) -> None:
    """Raise MjcfError for the first required element spec lacks.

    Args:
        spec: the MjSpec parsed from path, nothing applied yet.
        path: the MJCF file the scenario names (for the message).
    """
    bad = [(r, p) for r in REQUIRED if (p := _problem(spec, r)) is not None]
    if bad:
        r, p = bad[0]
        want = f"a {r.kind} in body '{r.body}' ({r.expect})" if r.kind == "site" else r.expect
        raise MjcfError(str(path), r.kind, r.name, p, want, len(bad) - 1)
