"""Failure events as limit states on the engine's outputs.

The EVENT grammar, and the QUANTITY grammar it is built on, live in one place:
`sepmj.uq.quantities` (docs/explanation/statistics.md, "Quantities and events"). Examples:

* ``d_rel@3<safe``: d_rel at +3 s below the safe distance (the dispersed one
  when `analysis.safe_distance_m` is a dispersion);
* ``clearance@0.6<0.5``, ``min_clearance@0.1..3<0.05``: clearances, m;
* ``rel_angle@0.6>5``, ``rel_rate@0.6>20``: relative attitude (deg) and rate
  (deg/s);
* ``t_reach@safe>0.5``: the safe distance reached later than +0.5 s;
* ``recontact``: the minimum clearance after the spring stroke below
  `analysis.recontact_threshold_m`.

The limit state is the margin g = output - threshold (``<``) or threshold -
output (``>``), so that g < 0 is the event; a world that failed numerically
gives NaN.
"""

from __future__ import annotations

import numpy as np

from sepmj.core.scenario import Scenario
from sepmj.sim.engine import RunResult
from sepmj.uq import mc, quantities, uncertainty
from sepmj.uq.quantities import SAFE_PATH, Event
from sepmj.uq.uncertainty import Param

__all__ = ["SAFE_PATH", "EngineLimitState", "Event", "margin", "parse_event"]


def parse_event(text: str, sc: Scenario, params: list[Param]) -> Event:
    """Parse an EVENT string against the scenario; SepmjError with one sentence if it is bad."""
    return quantities.parse_event(text, sc, [q.path for q in params])


def margin(ev: Event, res: RunResult, x: np.ndarray) -> np.ndarray:
    """The limit state g (n,), in the quantity's unit, of the worlds run with inputs
    x (n, P); NaN where failed."""
    safe = x[:, ev.threshold_param] if ev.threshold_param is not None else None
    return ev.margin(res, safe)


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
