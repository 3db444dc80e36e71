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
"""

from __future__ import annotations

import difflib
import math
import re
from dataclasses import dataclass

import numpy as np

from sepmj.core.errors import SepmjError
from sepmj.core.schema import Scenario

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
    """

    text: str
    name: str
    unit: str
    column: str
    index: int | None = None
    axis: int | None = None
    time_s: float | None = None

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


def parse_quantity(text: str, sc: Scenario) -> Quantity:
    """Parse a QUANTITY against the scenario; SepmjError with one sentence if bad."""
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


def review_quantities(sc: Scenario) -> list[Quantity]:
    """Every quantity the scenario measures besides d_rel and rel_pos, in table order:
    clearance, relative angle and rate at each analysis time, each window's
    minimum, and the reach times."""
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
        return "recontact" if self.text == "recontact" else self.quantity.name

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
