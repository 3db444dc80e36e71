"""The outputs a review asks about, named once: the grammar every command shares.

A QUANTITY is one number per world, read from a run (`RunResult`) or from a
campaign's samples table with the same meaning:

=============================  ======  ==========================================
QUANTITY                       unit    meaning
=============================  ======  ==========================================
``d_rel@T``                    m       CG-to-CG distance at analysis time T
``rel_x@T``, ``rel_y@T``,      m       payload minus booster CG, launch-site
``rel_z@T``                            frame, at T
``clearance@T``                m       surface-to-surface clearance at T
``rel_angle@T``                deg     angle between the stages' axes at T
``rel_rate@T``                 deg/s   |relative angular velocity| at T
``min_clearance@T0..T1``       m       smallest clearance over the window
                                       [T0, T1] (declared in
                                       ``analysis.clearance_windows_s``)
``min_clearance``              m       smallest clearance after release, once
                                       it has opened beyond the recontact
                                       threshold (what ``recontact`` tests)
``min_clearance_after_stroke`` m       smallest clearance from the spring
                                       stroke's end on
``t_reach@D``                  s       first time d_rel reaches D m (declared
                                       in ``analysis.reach_distances_m``);
                                       ``t_reach@safe``: the (dispersed) safe
                                       distance; +inf when never reached
=============================  ======  ==========================================

T is one of ``analysis.times_after_release_s``, in seconds after clamp release.
The names of stats.json (``d_rel_m``, ``rel_x_m``, ...) are accepted too.

An EVENT (a failure) is ``QUANTITY<THRESHOLD`` or ``QUANTITY>THRESHOLD``, the
threshold in the quantity's unit, or ``safe`` for the safe distance (``d_rel``
and ``clearance`` only); or ``recontact``, ``min_clearance`` at or below
``analysis.recontact_threshold_m``: the engine's recontact flag. Its limit
state is the margin
g = value - threshold (``<``) or threshold - value (``>``): g < 0 is the event.

A vehicle scenario (`sepmj.core.vschema.VehicleScenario`) senses each listed
pair, named "A-B" (e.g. ``payload-fairing_left``), and its quantities and
events are qualified by the pair: ``PAIR:QUANTITY`` and ``PAIR:EVENT``.

=============================  ======  ==========================================
vehicle QUANTITY               unit    meaning
=============================  ======  ==========================================
``PAIR:d_rel@T``               m       the pair's CG-to-CG distance at T
``PAIR:clearance@T``           m       its surface-to-surface clearance at T
``PAIR:min_clearance``         m       its smallest clearance once opened beyond
                                       the recontact threshold
``PAIR:t_reach@safe``          s       first time its safe measure (d_rel or
                                       clearance, the pair's ``safe_measure``)
                                       reaches its safe distance; +inf: never
``PAIR:d_rel_end``,            m       d_rel and clearance at the end of the run
``PAIR:clearance_end``
``any:min_clearance``          m       the smallest min_clearance of all pairs
=============================  ======  ==========================================

T is one of ``analysis.times_after_release_s``, on the run's clock (a vehicle's
times are). Vehicle EVENTs: ``PAIR:QUANTITY<THRESHOLD`` and ``>``, ``safe``
the pair's safe distance (its ``safe_distance_m``, else the analysis'; fixed:
the vehicle engine takes no safe distance per world); ``PAIR:recontact``, the
pair's recontact flag (``PAIR:min_clearance`` at or below the threshold), and
``any:recontact`` (or plain ``recontact``): some listed pair recontacts, i.e.
``any:min_clearance`` at or below it. A pair that never opens keeps its
starting clearance as its min_clearance (`sepmj.sim.nbody.watch`): its flag is
off while its margin says "event"; the packaged vehicles' pairs open at t = 0.
A name that is not a listed pair is an error naming the pairs; the paper
format's quantities keep their names, without a prefix.
"""

from __future__ import annotations

import difflib
import math
import re
from dataclasses import dataclass

import numpy as np

from sepmj.core.errors import SepmjError
from sepmj.core.schema import Scenario
from sepmj.core.vschema import VehicleScenario

# (run field, samples column, unit, kind of argument, axis of rel_pos or None)
_AT = {
    "d_rel": ("d_rel_m", "m", None),
    "rel_x": ("rel_pos_m", "m", 0),
    "rel_y": ("rel_pos_m", "m", 1),
    "rel_z": ("rel_pos_m", "m", 2),
    "clearance": ("clearance_at_m", "m", None),
    "rel_angle": ("rel_angle_deg", "deg", None),
    "rel_rate": ("rel_rate_deg_s", "deg/s", None),
}
_PLAIN = {
    "min_clearance": ("min_clearance_m", "m"),
    "min_clearance_after_stroke": ("min_clearance_after_stroke_m", "m"),
}
ALIASES = {
    "d_rel_m": "d_rel",
    "rel_x_m": "rel_x",
    "rel_y_m": "rel_y",
    "rel_z_m": "rel_z",
    "clearance_m": "clearance",
    "rel_angle_deg": "rel_angle",
    "rel_rate_deg_s": "rel_rate",
    "min_clearance_m": "min_clearance",
    "min_clearance_after_stroke_m": "min_clearance_after_stroke",
    "t_reach_s": "t_reach",
}
NAMES = (*_AT, "min_clearance", "t_reach", *_PLAIN)
# An analysis time matches when they agree to this (s): times are written with
# a few decimals in TOML and on the command line.
TIME_MATCH_S = 1e-9
GRAMMAR = (
    "d_rel@T, rel_x@T, rel_y@T, rel_z@T, clearance@T, rel_angle@T, rel_rate@T "
    "(T an analysis time, s), min_clearance@T0..T1 (a declared clearance window), "
    "min_clearance, min_clearance_after_stroke, t_reach@D (a declared reach "
    "distance, m) or t_reach@safe"
)
_EVENT = re.compile(r"^\s*(.+?)\s*([<>])\s*(\S+)\s*$")


@dataclass(frozen=True)
class Quantity:
    """A parsed QUANTITY.

    Attributes:
        text: canonical form, e.g. "clearance@0.6".
        name: one of NAMES.
        unit: "m", "s", "deg" or "deg/s".
        column: its field of `RunResult` and column of the samples table.
        index: the analysis time, window or reach column (None for plain ones).
        axis: the rel_pos axis for rel_x/y/z, else None.
        time_s: the analysis time, s (quantities at a time), else None.
        pair: a vehicle's pair ("A-B", or "any"), else None; the column is then
            "PAIR.FIELD" of the vehicle's samples table (`sepmj.uq.vehicle`).
    """

    text: str
    name: str
    unit: str
    column: str
    index: int | None = None
    axis: int | None = None
    time_s: float | None = None
    pair: str | None = None

    def values(self, source) -> np.ndarray:
        """(n,) the quantity of every world of a `RunResult` or samples table (dict)."""
        a = source[self.column] if isinstance(source, dict) else getattr(source, self.column)
        if a is None:
            raise SepmjError(f"{self.text}: this run did not measure {self.column}")
        a = np.asarray(a, dtype=float)
        if self.index is not None:
            a = a[:, self.index]
        if self.axis is not None:
            a = a[:, self.axis]
        return a

    @property
    def stats_name(self) -> str:
        """Its row name in stats.json: name with its unit, e.g. 'clearance_m'."""
        suffix = {"m": "_m", "s": "_s", "deg": "_deg", "deg/s": "_deg_s"}[self.unit]
        return self.name + suffix


def _unknown(text: str, name: str) -> SepmjError:
    near = difflib.get_close_matches(name, list(NAMES) + list(ALIASES), n=1)
    hint = f" (did you mean {near[0]}?)" if near else ""
    return SepmjError(f"{text!r}: unknown quantity {name!r}{hint}; quantities: {GRAMMAR}")


def _number(text: str, what: str, where: str) -> float:
    try:
        v = float(text.strip().removesuffix("s") if what == "time" else text)
    except ValueError:
        v = math.nan
    if not math.isfinite(v):
        raise SepmjError(f"{where!r}: the {what} {text!r} is not a finite number")
    return v


def _time_index(t: float, sc: Scenario, where: str) -> int:
    times = list(sc.analysis.times_after_release_s)
    hits = [j for j, tj in enumerate(times) if abs(tj - t) <= TIME_MATCH_S]
    if not hits:
        raise SepmjError(
            f"{where!r}: +{t:g} s is not an analysis time; the scenario's "
            f"analysis.times_after_release_s are {', '.join(f'{x:g}' for x in times)}"
        )
    return hits[0]


# A vehicle pair's quantities: name -> (PairResult field, unit); those at a time first.
_PAIR_AT = {"d_rel": ("d_rel_m", "m"), "clearance": ("clearance_at_m", "m")}
_PAIR_PLAIN = {
    "min_clearance": ("min_clearance_m", "m"),
    "d_rel_end": ("d_rel_end_m", "m"),
    "clearance_end": ("clearance_end_m", "m"),
}
PAIR_GRAMMAR = (
    "PAIR:d_rel@T, PAIR:clearance@T (T an analysis time, s), PAIR:min_clearance, "
    "PAIR:t_reach@safe, PAIR:d_rel_end, PAIR:clearance_end, any:min_clearance"
)
ANY = "any"


def pair_names(sc: VehicleScenario) -> list[str]:
    """The listed pairs' names, "A-B", in order."""
    return [p.name for p in sc.pairs]


def split_pair(text: str, sc: VehicleScenario) -> tuple[str, str]:
    """(PAIR, rest) of a vehicle's "PAIR:..." text; "B-A" names the pair "A-B".

    Raises:
        SepmjError: no prefix, or one that is not a listed pair nor "any".
    """
    names = pair_names(sc)
    head, colon, rest = (x.strip() for x in text.strip().partition(":"))
    if not colon:
        raise SepmjError(
            f"{text.strip()!r}: a vehicle's quantities name their pair, PAIR:QUANTITY "
            f"(e.g. {names[0] if names else 'a-b'}:min_clearance); pairs: "
            f"{', '.join(names) or 'none listed'}"
        )
    if head == ANY:
        return ANY, rest
    for p in sc.pairs:
        if head in (p.name, f"{p.b}-{p.a}"):
            return p.name, rest
    near = difflib.get_close_matches(head, names, n=1)
    hint = f" (did you mean {near[0]}?)" if near else ""
    raise SepmjError(
        f"{text.strip()!r}: {head!r} is not a pair of vehicle '{sc.name}'{hint}; "
        f"pairs: {', '.join(names) or 'none listed'}, or any"
    )


def _parse_pair_quantity(text: str, sc: VehicleScenario) -> Quantity:
    s = text.strip()
    pair, rest = split_pair(s, sc)
    name, at, arg = (p.strip() for p in rest.partition("@"))
    name = ALIASES.get(name, name)
    where = f"{pair}:{rest}"
    if pair == ANY:
        if name == "min_clearance" and not at:
            return Quantity("any:min_clearance", name, "m", "any.min_clearance_m", pair=ANY)
        raise SepmjError(f"{s!r}: 'any' qualifies min_clearance and recontact only")
    if name in _PAIR_PLAIN and not at:
        field, unit = _PAIR_PLAIN[name]
        return Quantity(f"{pair}:{name}", name, unit, f"{pair}.{field}", pair=pair)
    if name in _PAIR_AT and at and arg:
        field, unit = _PAIR_AT[name]
        j = _time_index(_number(arg, "time", where), sc, where)
        tj = float(sc.analysis.times_after_release_s[j])
        return Quantity(f"{pair}:{name}@{tj:g}", name, unit, f"{pair}.{field}", j, None, tj, pair)
    if name == "t_reach" and arg == "safe":
        return Quantity(f"{pair}:t_reach@safe", name, "s", f"{pair}.t_reach_safe_s", pair=pair)
    known = [*_PAIR_AT, *_PAIR_PLAIN, "t_reach"]
    near = difflib.get_close_matches(name, known, n=1)
    hint = f" (did you mean {near[0]}?)" if near else ""
    raise SepmjError(f"{s!r}: {rest!r} is not a pair quantity{hint}; quantities: {PAIR_GRAMMAR}")


def parse_quantity(text: str, sc: Scenario) -> Quantity:
    """Parse a QUANTITY against the scenario; SepmjError with one sentence if bad."""
    if isinstance(sc, VehicleScenario):
        return _parse_pair_quantity(text, sc)
    s = text.strip()
    name, at, arg = (p.strip() for p in s.partition("@"))
    name = ALIASES.get(name, name)
    if name in _PLAIN and not at:
        col, unit = _PLAIN[name]
        return Quantity(name, name, unit, col)
    if name not in NAMES:
        raise _unknown(s, name)
    if not at or not arg:
        raise SepmjError(f"{s!r}: {name} needs @{'D' if name == 't_reach' else 'T'}; {GRAMMAR}")
    if name in _AT:
        col, unit, axis = _AT[name]
        t = _number(arg, "time", s)
        j = _time_index(t, sc, s)
        tj = float(sc.analysis.times_after_release_s[j])
        return Quantity(f"{name}@{tj:g}", name, unit, col, j, axis, tj)
    if name == "min_clearance":
        lo, dots, hi = arg.partition("..")
        if not dots:
            raise SepmjError(f"{s!r}: a window is T0..T1, e.g. min_clearance@0.1..3")
        t0, t1 = _number(lo, "time", s), _number(hi, "time", s)
        wins = [tuple(w) for w in sc.analysis.clearance_windows_s]
        for j, (a, b) in enumerate(wins):
            if abs(a - t0) <= TIME_MATCH_S and abs(b - t1) <= TIME_MATCH_S:
                return Quantity(f"min_clearance@{a:g}..{b:g}", name, "m",
                                "min_clearance_window_m", j)  # fmt: skip
        have = ", ".join(f"{a:g}..{b:g}" for a, b in wins) or "none"
        raise SepmjError(
            f"{s!r}: {t0:g}..{t1:g} s is not a declared window; add [{t0:g}, {t1:g}] to "
            f"analysis.clearance_windows_s (the scenario's: {have})"
        )
    # t_reach
    if arg == "safe":
        return Quantity("t_reach@safe", name, "s", "t_reach_s", 0)
    d = _number(arg, "distance", s)
    dists = list(sc.analysis.reach_distances_m)
    for j, dj in enumerate(dists):
        if abs(dj - d) <= 1e-9 * max(1.0, abs(d)):
            return Quantity(f"t_reach@{dj:g}", name, "s", "t_reach_s", j + 1)
    have = ", ".join(f"{x:g}" for x in dists) or "none"
    raise SepmjError(
        f"{s!r}: {d:g} m is not a declared reach distance; add it to "
        f"analysis.reach_distances_m (the scenario's: {have}), or use t_reach@safe"
    )


def pair_quantities(sc: VehicleScenario) -> list[Quantity]:
    """Every quantity of a vehicle, pair by pair in the pairs' order: d_rel and
    clearance at each analysis time, min_clearance, t_reach@safe, d_rel and
    clearance at the end; then any:min_clearance."""
    out = []
    for p in sc.pairs:
        for name in _PAIR_AT:
            for t in sc.analysis.times_after_release_s:
                out.append(parse_quantity(f"{p.name}:{name}@{t:g}", sc))
        out.append(parse_quantity(f"{p.name}:min_clearance", sc))
        out.append(parse_quantity(f"{p.name}:t_reach@safe", sc))
        out.append(parse_quantity(f"{p.name}:d_rel_end", sc))
        out.append(parse_quantity(f"{p.name}:clearance_end", sc))
    if sc.pairs:
        out.append(parse_quantity("any:min_clearance", sc))
    return out


def review_quantities(sc: Scenario) -> list[Quantity]:
    """Every quantity the scenario measures besides d_rel and rel_pos, in table order:
    clearance, relative angle and rate at each analysis time, each window's
    minimum, and the reach times (a vehicle: `pair_quantities`)."""
    if isinstance(sc, VehicleScenario):
        return pair_quantities(sc)
    out = []
    for t in sc.analysis.times_after_release_s:
        for name in ("clearance", "rel_angle", "rel_rate"):
            out.append(parse_quantity(f"{name}@{t:g}", sc))
    for a, b in sc.analysis.clearance_windows_s:
        out.append(parse_quantity(f"min_clearance@{a:g}..{b:g}", sc))
    out.append(parse_quantity("t_reach@safe", sc))
    for d in sc.analysis.reach_distances_m:
        out.append(parse_quantity(f"t_reach@{d:g}", sc))
    return out


@dataclass(frozen=True)
class Event:
    """A parsed EVENT.

    Attributes:
        text: the EVENT as given.
        quantity: what it tests (recontact: min_clearance, against the next float
            above the threshold, so that g < 0 is exactly the engine's flag).
        below: True when the event is quantity < threshold.
        threshold: the fixed threshold in the quantity's unit (None when it is
            the dispersed safe distance).
        threshold_param: index of the dispersed safe distance in x (None if fixed).
    """

    text: str
    quantity: Quantity
    below: bool
    threshold: float | None
    threshold_param: int | None

    @property
    def output(self) -> str:
        if self.text == "recontact" or self.text.endswith(":recontact"):
            return "recontact"
        return self.quantity.name

    def margin(self, source, safe_m: np.ndarray | None = None) -> np.ndarray:
        """The limit state g (n,), in the quantity's unit; NaN where a world failed.

        Args:
            source: a `RunResult` or a samples table (dict).
            safe_m: (n,) the per-world safe distance when the threshold is the
                dispersed one.
        """
        v = self.quantity.values(source)
        thr = self.threshold if self.threshold_param is None else safe_m
        g = v - thr if self.below else thr - v
        failed = source["failed"] if isinstance(source, dict) else source.failed
        with np.errstate(invalid="ignore"):
            return np.where(np.asarray(failed, bool), np.nan, np.asarray(g, dtype=float))


SAFE_PATH = "analysis.safe_distance_m"


def parse_event(text: str, sc: Scenario, param_paths: list[str]) -> Event:
    """Parse an EVENT against the scenario; SepmjError with one sentence if it is bad.

    Args:
        param_paths: the dispersed parameters' paths, in the order of x.
    """
    if isinstance(sc, VehicleScenario):
        return _parse_pair_event(text, sc, param_paths)
    s = text.strip()
    if s == "recontact":
        # the engine's flag, min_clearance <= threshold: g < 0 exactly then
        q = parse_quantity("min_clearance", sc)
        thr = float(np.nextafter(sc.analysis.recontact_threshold_m, np.inf))
        return Event(s, q, True, thr, None)
    m = _EVENT.match(s)
    if not m:
        raise SepmjError(
            f"event {text!r} is not QUANTITY<THRESHOLD or QUANTITY>THRESHOLD (e.g. "
            f"d_rel@3<safe, clearance@0.6<0.5, t_reach@safe>0.5) nor 'recontact'; "
            f"quantities: {GRAMMAR}"
        )
    q_text, op, thr_text = m.groups()
    try:
        q = parse_quantity(q_text, sc)
    except SepmjError as e:
        raise SepmjError(f"event {text!r}: {e}") from None
    below = op == "<"
    if thr_text == "safe":
        if q.name not in ("d_rel", "clearance"):
            raise SepmjError(
                f"event {text!r}: 'safe' is a distance: use it with d_rel or clearance"
            )
        if SAFE_PATH in param_paths:
            return Event(s, q, below, None, param_paths.index(SAFE_PATH))
        return Event(s, q, below, float(sc.analysis.safe_distance_m), None)
    try:
        thr = float(thr_text)
    except ValueError:
        thr = math.nan
    if not math.isfinite(thr):
        raise SepmjError(
            f"event {text!r}: the threshold {thr_text!r} is neither a finite number "
            f"({q.unit}) nor 'safe'"
        )
    return Event(s, q, below, thr, None)


def _parse_pair_event(text: str, sc: VehicleScenario, param_paths: list[str]) -> Event:
    """A vehicle's EVENT: PAIR:recontact, any:recontact (or recontact), or
    PAIR:QUANTITY<THRESHOLD / >THRESHOLD (module docstring). param_paths: unused
    (no threshold of a vehicle's event is dispersed)."""
    s = text.strip()
    if s == "recontact":
        s = f"{ANY}:recontact"
    try:
        if s.partition(":")[2].strip() == "recontact":
            pair, _ = split_pair(s, sc)
            q = parse_quantity(f"{pair}:min_clearance", sc)
            thr = float(np.nextafter(sc.analysis.recontact_threshold_m, np.inf))
            return Event(f"{pair}:recontact", q, True, thr, None)
        m = _EVENT.match(s)
        if not m:
            names = pair_names(sc)
            ex = names[0] if names else "a-b"
            raise SepmjError(
                f"event {text!r} is not PAIR:QUANTITY<THRESHOLD or PAIR:QUANTITY>THRESHOLD "
                f"(e.g. {ex}:clearance@1<2.5, {ex}:t_reach@safe>1.5) nor PAIR:recontact or "
                f"any:recontact; quantities: {PAIR_GRAMMAR}; pairs: {', '.join(names)}"
            )
        q_text, op, thr_text = m.groups()
        q = parse_quantity(q_text, sc)
    except SepmjError as e:
        msg = str(e)
        raise SepmjError(msg if msg.startswith("event ") else f"event {text!r}: {msg}") from None
    below = op == "<"
    if thr_text == "safe":
        if q.name not in ("d_rel", "clearance") or q.pair == ANY:
            raise SepmjError(
                f"event {text!r}: 'safe' is a pair's distance: use it with PAIR:d_rel or "
                "PAIR:clearance"
            )
        # fixed: the vehicle engine takes no safe distance per world (it is not dispersed)
        pr = next(p for p in sc.pairs if p.name == q.pair)
        return Event(s, q, below, float(pr.safe_distance_m or sc.analysis.safe_distance_m), None)
    try:
        thr = float(thr_text)
    except ValueError:
        thr = math.nan
    if not math.isfinite(thr):
        raise SepmjError(
            f"event {text!r}: the threshold {thr_text!r} is neither a finite number "
            f"({q.unit}) nor 'safe'"
        )
    return Event(s, q, below, thr, None)
