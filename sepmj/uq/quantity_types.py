"""The parsed forms of the one QUANTITY and EVENT grammar (`sepmj.uq.quantities`):
`Quantity` and `Event`, and the number and analysis-time readers both the
paper format's grammar and a vehicle's (`sepmj.uq.pairquantities`) use."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from sepmj.core.errors import SepmjError
from sepmj.core.schema import Scenario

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

# An analysis time matches when they agree to this (s): times are written with
# a few decimals in TOML and on the command line.
TIME_MATCH_S = 1e-9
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


def _number(text: str, what: str, where: str) -> float:
    try:
        v = float(text.strip().removesuffix("s") if what == "time" else text)
    except ValueError:
        v = math.nan
    if not math.isfinite(v):
        raise SepmjError(f"{where!r}: the {what} {text!r} is not a finite number")
    return v


def read_threshold(text: str, thr_text: str, unit: str) -> float:
    """An EVENT's numeric threshold; SepmjError naming the event if it is not finite."""
    try:
        thr = float(thr_text)
    except ValueError:
        thr = math.nan
    if not math.isfinite(thr):
        raise SepmjError(
            f"event {text!r}: the threshold {thr_text!r} is neither a finite number "
            f"({unit}) nor 'safe'"
        )
    return thr


def _time_index(t: float, sc: Scenario, where: str) -> int:
    times = list(sc.analysis.times_after_release_s)
    hits = [j for j, tj in enumerate(times) if abs(tj - t) <= TIME_MATCH_S]
    if not hits:
        raise SepmjError(
            f"{where!r}: +{t:g} s is not an analysis time; the scenario's "
            f"analysis.times_after_release_s are {', '.join(f'{x:g}' for x in times)}"
        )
    return hits[0]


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
        threshold_column: a vehicle's 'safe': the samples column of the pair's
            safe distance per world ("PAIR.safe_distance_m"), which the margin
            reads (threshold is then the scenario's, for a reader of moments).
    """

    text: str
    quantity: Quantity
    below: bool
    threshold: float | None
    threshold_param: int | None
    threshold_column: str | None = None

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
        if self.threshold_column is not None:  # per world, from the run itself
            col = self.threshold_column
            thr = np.asarray(
                source[col] if isinstance(source, dict) else getattr(source, col), float
            )
        g = v - thr if self.below else thr - v
        failed = source["failed"] if isinstance(source, dict) else source.failed
        with np.errstate(invalid="ignore"):
            return np.where(np.asarray(failed, bool), np.nan, np.asarray(g, dtype=float))
