"""A vehicle's quantities and events, named by pair (`sepmj.uq.quantities`'s
docstring has the grammar): PAIR:QUANTITY, PAIR:EVENT, any:recontact; and a
mechanism's event times, SPRING:stroke_end and PARACHUTE:line_stretch."""

from __future__ import annotations

import difflib

import numpy as np

from sepmj.core.errors import SepmjError
from sepmj.core.vschema import VehicleScenario
from sepmj.uq.quantity_types import (
    _EVENT,
    ALIASES,
    TIME_MATCH_S,
    Event,
    Quantity,
    _number,
    _time_index,
    read_threshold,
)

# A vehicle pair's quantities: name -> (PairResult field, unit); those at a time first.
_PAIR_AT = {
    "d_rel": ("d_rel_m", "m"),
    "clearance": ("clearance_at_m", "m"),
    "rel_angle": ("rel_angle_deg", "deg"),
    "rel_rate": ("rel_rate_deg_s", "deg/s"),
}
# A mechanism's event times: name -> (its section, samples column prefix).
_MECHANISM = {
    "stroke_end": ("springs", "stroke_end_s:"),
    "line_stretch": ("parachutes", "line_stretch_s:"),
}
_PAIR_PLAIN = {
    "min_clearance": ("min_clearance_m", "m"),
    "d_rel_end": ("d_rel_end_m", "m"),
    "clearance_end": ("clearance_end_m", "m"),
}
PAIR_GRAMMAR = (
    "PAIR:d_rel@T, PAIR:clearance@T, PAIR:rel_angle@T, PAIR:rel_rate@T (T an analysis "
    "time, s), PAIR:min_clearance, PAIR:min_clearance@T0..T1 (a declared clearance "
    "window), PAIR:t_reach@safe, PAIR:t_reach@D (D in analysis.reach_distances_m), "
    "PAIR:d_rel_end, PAIR:clearance_end, any:min_clearance, SPRING:stroke_end, "
    "PARACHUTE:line_stretch"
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


def _mechanism_quantity(text: str, sc: VehicleScenario) -> Quantity | None:
    """SPRING:stroke_end or PARACHUTE:line_stretch (run time s, inf: never), or
    None when text is not one; SepmjError naming the mechanisms for an unknown name."""
    head, colon, rest = (x.strip() for x in text.strip().partition(":"))
    if not colon or rest not in _MECHANISM or head in pair_names(sc):
        return None
    section, prefix = _MECHANISM[rest]
    names = [m.name for m in getattr(sc, section)]
    if head not in names:
        kind = section.removesuffix("s")
        raise SepmjError(
            f"{text.strip()!r}: {head!r} is not a {kind} of vehicle '{sc.name}'; "
            f"{section}: {', '.join(names) or 'none'}"
        )
    return Quantity(f"{head}:{rest}", rest, "s", prefix + head, pair=head)


def parse_pair_quantity(text: str, sc: VehicleScenario) -> Quantity:
    s = text.strip()
    mq = _mechanism_quantity(s, sc)
    if mq is not None:
        return mq
    pair, rest = split_pair(s, sc)
    name, at, arg = (p.strip() for p in rest.partition("@"))
    name = ALIASES.get(name, name)
    where = f"{pair}:{rest}"
    if pair == ANY:
        if name == "min_clearance" and not at:
            return Quantity("any:min_clearance", name, "m", "any.min_clearance_m", pair=ANY)
        raise SepmjError(f"{s!r}: 'any' qualifies min_clearance and recontact only")
    if name == "min_clearance" and at and ".." in arg:
        return _window_quantity(pair, arg, sc, where)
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
    if name == "t_reach" and arg:
        return _reach_quantity(pair, arg, sc, where)
    known = [*_PAIR_AT, *_PAIR_PLAIN, "t_reach", *_MECHANISM]
    near = difflib.get_close_matches(name, known, n=1)
    hint = f" (did you mean {near[0]}?)" if near else ""
    raise SepmjError(f"{s!r}: {rest!r} is not a pair quantity{hint}; quantities: {PAIR_GRAMMAR}")


def _window_quantity(pair: str, arg: str, sc: VehicleScenario, where: str) -> Quantity:
    """PAIR:min_clearance@T0..T1, T0..T1 one of analysis.clearance_windows_s."""
    lo, _, hi = arg.partition("..")
    t0, t1 = _number(lo, "time", where), _number(hi, "time", where)
    wins = [tuple(w) for w in sc.analysis.clearance_windows_s]
    for j, (a, b) in enumerate(wins):
        if abs(a - t0) <= TIME_MATCH_S and abs(b - t1) <= TIME_MATCH_S:
            column = f"{pair}.min_clearance_window_m"
            return Quantity(f"{pair}:min_clearance@{a:g}..{b:g}", "min_clearance", "m", column, j,
                            pair=pair)  # fmt: skip
    have = ", ".join(f"{a:g}..{b:g}" for a, b in wins) or "none"
    raise SepmjError(
        f"{where!r}: {t0:g}..{t1:g} s is not a declared window; add [{t0:g}, {t1:g}] to "
        f"analysis.clearance_windows_s (the scenario's: {have})"
    )


def _reach_quantity(pair: str, arg: str, sc: VehicleScenario, where: str) -> Quantity:
    """PAIR:t_reach@D, D one of analysis.reach_distances_m (m)."""
    dist = _number(arg.removesuffix("m"), "distance", where)
    have = list(sc.analysis.reach_distances_m)
    for j, x in enumerate(have):
        if abs(x - dist) <= 1e-9 * max(1.0, abs(x)):
            return Quantity(f"{pair}:t_reach@{x:g}", "t_reach", "s", f"{pair}.t_reach_s", j,
                            pair=pair)  # fmt: skip
    listed = ", ".join(f"{x:g}" for x in have) or "none"
    raise SepmjError(
        f"{where!r}: {dist:g} m is not a reach distance; add it to "
        f"analysis.reach_distances_m (the scenario's: {listed}), or use t_reach@safe"
    )


def pair_quantities(sc: VehicleScenario) -> list[Quantity]:
    """Every quantity of a vehicle, pair by pair in the pairs' order: d_rel,
    clearance, rel_angle and rel_rate at each analysis time, min_clearance, each
    window's minimum, t_reach@safe and at each reach distance, d_rel and
    clearance at the end; then any:min_clearance; then each spring's stroke end
    and each parachute's line stretch."""
    out = []
    for p in sc.pairs:
        for name in _PAIR_AT:
            for t in sc.analysis.times_after_release_s:
                out.append(parse_pair_quantity(f"{p.name}:{name}@{t:g}", sc))
        out.append(parse_pair_quantity(f"{p.name}:min_clearance", sc))
        for a, b in sc.analysis.clearance_windows_s:
            out.append(parse_pair_quantity(f"{p.name}:min_clearance@{a:g}..{b:g}", sc))
        out.append(parse_pair_quantity(f"{p.name}:t_reach@safe", sc))
        for dist in sc.analysis.reach_distances_m:
            out.append(parse_pair_quantity(f"{p.name}:t_reach@{dist:g}", sc))
        out.append(parse_pair_quantity(f"{p.name}:d_rel_end", sc))
        out.append(parse_pair_quantity(f"{p.name}:clearance_end", sc))
    if sc.pairs:
        out.append(parse_pair_quantity("any:min_clearance", sc))
    out += [parse_pair_quantity(f"{x.name}:stroke_end", sc) for x in sc.springs]
    out += [parse_pair_quantity(f"{x.name}:line_stretch", sc) for x in sc.parachutes]
    return out


def parse_pair_event(text: str, sc: VehicleScenario, param_paths: list[str]) -> Event:
    """A vehicle's EVENT: PAIR:recontact, any:recontact (or recontact), or
    PAIR:QUANTITY<THRESHOLD / >THRESHOLD (module docstring). param_paths: unused
    (no threshold of a vehicle's event is dispersed)."""
    s = text.strip()
    if s == "recontact":
        s = f"{ANY}:recontact"
    try:
        if s.partition(":")[2].strip() == "recontact":
            pair, _ = split_pair(s, sc)
            q = parse_pair_quantity(f"{pair}:min_clearance", sc)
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
        q = parse_pair_quantity(q_text, sc)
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
        # per world: the pair's safe distance column of the samples (a dispersed
        # one is each sample's own); threshold: the scenario's, for a reader of moments
        pr = next(p for p in sc.pairs if p.name == q.pair)
        nominal = float(pr.safe_distance_m or sc.analysis.safe_distance_m)
        return Event(s, q, below, nominal, None, f"{pr.name}.safe_distance_m")
    return Event(s, q, below, read_threshold(text, thr_text, q.unit), None)
