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
``PAIR:rel_angle@T``           deg     the angle between its bodies' x axes at T
``PAIR:rel_rate@T``            deg/s   their relative angular rate at T
``PAIR:min_clearance``         m       its smallest clearance once opened beyond
                                       the recontact threshold
``PAIR:t_reach@safe``          s       first time its safe measure (d_rel or
                                       clearance, the pair's ``safe_measure``)
                                       reaches its safe distance; +inf: never
``PAIR:t_reach@D``             s       first time d_rel reaches D m (declared
                                       in ``analysis.reach_distances_m``)
``PAIR:d_rel_end``,            m       d_rel and clearance at the end of the run
``PAIR:clearance_end``
``any:min_clearance``          m       the smallest min_clearance of all pairs
``SPRING:stroke_end``          s       when the spring reaches its free length
``PARACHUTE:line_stretch``     s       when the parachute's riser goes taut
=============================  ======  ==========================================

T is one of ``analysis.times_after_release_s``, on the run's clock (a vehicle's
times are). Vehicle EVENTs: ``PAIR:QUANTITY<THRESHOLD`` and ``>``, ``safe``
the pair's safe distance (its ``safe_distance_m``, else the analysis'), each
world's own (a dispersed one: the sample's, column ``PAIR.safe_distance_m``,
`Event.threshold_column`); ``PAIR:recontact``, the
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

import numpy as np

from sepmj.core.errors import SepmjError
from sepmj.core.schema import Scenario
from sepmj.core.vschema import VehicleScenario
from sepmj.uq.pairquantities import (  # noqa: F401  (re-exported)
    ANY,
    PAIR_GRAMMAR,
    pair_names,
    pair_quantities,
    parse_pair_event,
    parse_pair_quantity,
    split_pair,
)
from sepmj.uq.quantity_types import (  # noqa: F401  (re-exported)
    _EVENT,
    ALIASES,
    TIME_MATCH_S,
    Event,
    Quantity,
    _number,
    _time_index,
    read_threshold,
)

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
NAMES = (*_AT, "min_clearance", "t_reach", *_PLAIN)
GRAMMAR = (
    "d_rel@T, rel_x@T, rel_y@T, rel_z@T, clearance@T, rel_angle@T, rel_rate@T "
    "(T an analysis time, s), min_clearance@T0..T1 (a declared clearance window), "
    "min_clearance, min_clearance_after_stroke, t_reach@D (a declared reach "
    "distance, m) or t_reach@safe"
)


def _unknown(text: str, name: str) -> SepmjError:
    near = difflib.get_close_matches(name, list(NAMES) + list(ALIASES), n=1)
    hint = f" (did you mean {near[0]}?)" if near else ""
    return SepmjError(f"{text!r}: unknown quantity {name!r}{hint}; quantities: {GRAMMAR}")


def parse_quantity(text: str, sc: Scenario) -> Quantity:
    """Parse a QUANTITY against the scenario; SepmjError with one sentence if bad."""
    if isinstance(sc, VehicleScenario):
        return parse_pair_quantity(text, sc)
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


SAFE_PATH = "analysis.safe_distance_m"


def parse_event(text: str, sc: Scenario, param_paths: list[str]) -> Event:
    """Parse an EVENT against the scenario; SepmjError with one sentence if it is bad.

    Args:
        param_paths: the dispersed parameters' paths, in the order of x.
    """
    if isinstance(sc, VehicleScenario):
        return parse_pair_event(text, sc, param_paths)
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
    return Event(s, q, below, read_threshold(text, thr_text, q.unit), None)
