"""Failure events of the paper case as limit states on the engine's outputs.

An EVENT string names an output, when, and a threshold:

* ``d_rel@3<safe``: d_rel (CG to CG, m) at +3 s after release below the safe
  distance; the safe distance is dispersed when `analysis.safe_distance_m` is
  one of the dispersions, else the scenario's value;
* ``d_rel@0.6<20``: the same against a fixed threshold, m; ``rel_x``, ``rel_y``,
  ``rel_z`` (payload minus booster CG, launch-site frame, m) are outputs too,
  and ``>`` asks for the output above the threshold;
* ``recontact``: the minimum clearance after the spring stroke at or below
  `analysis.recontact_threshold_m`.

The time must be one of `analysis.times_after_release_s`. The limit state is
the margin g = output - threshold (``<``) or threshold - output (``>``), so that
g < 0 is the event, in metres; a world that failed numerically gives NaN.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from sepmj.core.errors import SepmjError
from sepmj.core.scenario import Scenario
from sepmj.sim.engine import RunResult
from sepmj.uq import mc, uncertainty
from sepmj.uq.uncertainty import Param

SAFE_PATH = "analysis.safe_distance_m"
OUTPUTS = {"d_rel": None, "rel_x": 0, "rel_y": 1, "rel_z": 2}  # name -> rel_pos axis
# An analysis time matches the EVENT's when they agree to this (s): the times are
# written with a few decimals in TOML and on the command line.
TIME_MATCH_S = 1e-9
_PATTERN = re.compile(r"^\s*([a-z_]+)\s*@\s*([^<>]+?)\s*([<>])\s*(\S+)\s*$")


@dataclass(frozen=True)
class Event:
    """A parsed EVENT.

    Attributes:
        text: the EVENT as given.
        output: "d_rel", "rel_x", "rel_y", "rel_z" or "recontact".
        time_s: analysis time after release, s (None for recontact).
        time_index: its index in `analysis.times_after_release_s` (None for recontact).
        below: True when the event is output < threshold.
        threshold_m: the fixed threshold, m (None when it is the dispersed safe distance).
        threshold_param: index of the dispersed safe distance in x (None if fixed).
    """

    text: str
    output: str
    time_s: float | None
    time_index: int | None
    below: bool
    threshold_m: float | None
    threshold_param: int | None


def parse_event(text: str, sc: Scenario, params: list[Param]) -> Event:
    """Parse an EVENT string against the scenario; SepmjError with one sentence if it is bad."""
    s = text.strip()
    if s == "recontact":
        return Event(s, "recontact", None, None, True, sc.analysis.recontact_threshold_m, None)
    m = _PATTERN.match(s)
    if not m:
        raise SepmjError(
            f"event {text!r} is not OUTPUT@T<THRESHOLD (e.g. d_rel@3<safe or d_rel@0.6<20) "
            "nor 'recontact'"
        )
    name, t_txt, op, thr_txt = m.groups()
    if name not in OUTPUTS:
        raise SepmjError(
            f"event {text!r}: unknown output {name!r}; choose one of "
            f"{', '.join(OUTPUTS)} or the event 'recontact'"
        )
    try:
        t = float(t_txt)
    except ValueError:
        raise SepmjError(f"event {text!r}: the time {t_txt!r} is not a number of seconds") from None
    times = list(sc.analysis.times_after_release_s)
    hits = [j for j, tj in enumerate(times) if abs(tj - t) <= TIME_MATCH_S]
    if not hits:
        raise SepmjError(
            f"event {text!r}: +{t:g} s is not an analysis time; the scenario's "
            f"analysis.times_after_release_s are {', '.join(f'{x:g}' for x in times)}"
        )
    paths = [q.path for q in params]
    if thr_txt == "safe":
        if SAFE_PATH in paths:
            return Event(s, name, t, hits[0], op == "<", None, paths.index(SAFE_PATH))
        return Event(s, name, t, hits[0], op == "<", float(sc.analysis.safe_distance_m), None)
    try:
        thr = float(thr_txt)
    except ValueError:
        thr = math.nan
    if not math.isfinite(thr):
        raise SepmjError(
            f"event {text!r}: the threshold {thr_txt!r} is neither a finite number of metres "
            "nor 'safe'"
        )
    return Event(s, name, t, hits[0], op == "<", thr, None)


def margin(ev: Event, res: RunResult, x: np.ndarray) -> np.ndarray:
    """The limit state g (n,), m, of the worlds run with inputs x (n, P); NaN where failed."""
    if ev.output == "recontact":
        out = res.min_clearance_after_stroke_m
    elif OUTPUTS[ev.output] is None:
        out = res.d_rel_m[:, ev.time_index]
    else:
        out = res.rel_pos_m[:, ev.time_index, OUTPUTS[ev.output]]
    thr = x[:, ev.threshold_param] if ev.threshold_param is not None else ev.threshold_m
    g = out - thr if ev.below else thr - out
    return np.where(res.failed, np.nan, np.asarray(g, dtype=float))


class EngineLimitState:
    """g(U) of an event: standard normals (n, P) -> physical x -> one engine batch -> (n,).

    Counts the worlds it ran (`runs`) and keeps every evaluation (`history`)
    so that a command can report them.
    """

    def __init__(self, ev: Event, sc: Scenario, params: list[Param], *, nthread: int = 0):
        self.ev, self.sc, self.params, self.nthread = ev, sc, params, nthread
        self.corr = uncertainty.correlation_matrix(sc)
        self.runs = 0
        self.failed = 0

    def __call__(self, u: np.ndarray) -> np.ndarray:
        u = np.atleast_2d(np.asarray(u, dtype=float))
        x = uncertainty.normal_to_physical(self.params, self.corr, u)
        res = mc.run_samples(self.sc, self.params, x, nthread=self.nthread)
        self.runs += len(u)
        self.failed += int(np.count_nonzero(res.failed))
        return margin(self.ev, res, x)

    def to_physical(self, u: np.ndarray) -> np.ndarray:
        """(P,) or (n, P) standard normal point(s) in physical units."""
        u = np.asarray(u, dtype=float)
        return uncertainty.normal_to_physical(self.params, self.corr, np.atleast_2d(u)).reshape(
            u.shape
        )
